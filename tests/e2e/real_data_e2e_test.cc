// Imports of real captures: the fixtures in tests/data always, the larger excerpts in
// ../shared/data when present (skipped with a message otherwise).
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <fstream>

#include "scenelabel/io/annotations.h"
#include "scenelabel/io/camera_intrinsics.h"
#include "scenelabel/io/image_io.h"
#include "scenelabel/io/json_util.h"
#include "scenelabel/io/ply_io.h"
#include "scenelabel/io/poses.h"
#include "scenelabel/io/scene_layout.h"
#include "scenelabel/io/stray_capture.h"
#include "scenelabel/util/text.h"
#include "testing/testing.h"

namespace scenelabel {
namespace {
namespace fs = std::filesystem;
using testing::RunCli;
using testing::TempDir;

fs::path Import(const TempDir& dir, const fs::path& capture, std::vector<std::string> extra = {}) {
  std::vector<std::string> args = {"import", capture.string(), "--out", (dir / "ds").string()};
  args.insert(args.end(), extra.begin(), extra.end());
  const testing::CliResult r = RunCli(args);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  const fs::path scene = dir / "ds" / capture.filename();
  const testing::CliResult check = RunCli({"check", scene.string()});
  EXPECT_EQ(check.exit_code, 0) << check.err;
  return scene;
}

TEST(RealData, StrayDepthOnlyCapture) {
  SL_REQUIRE_SHARED_DATA("stray-eyeq-capture-a");
  TempDir dir;
  const fs::path capture = testing::SharedRealDataDir() / "stray-eyeq-capture-a";
  const fs::path scene = Import(dir, capture);
  EXPECT_EQ(ReadFramesCsv(scene / "frames.csv").size(), 580u);
  EXPECT_FALSE(fs::exists(scene / "color"));
  const CameraIntrinsics in = ReadCameraIntrinsics(scene / "camera_intrinsics.json");
  PinholeCamera video{1920, 1440, 1327.616, 1327.616, 969.81036, 715.57684};
  const PinholeCamera expected = video.Scaled(256, 192);
  EXPECT_EQ(in.color.width, 256);
  EXPECT_EQ(in.color.height, 192);
  EXPECT_DOUBLE_EQ(in.color.fx, expected.fx);
  EXPECT_DOUBLE_EQ(in.color.cx, expected.cx);
  EXPECT_DOUBLE_EQ(in.color.cy, expected.cy);
  EXPECT_DOUBLE_EQ(in.fps, 60.0);
  EXPECT_EQ(ReadCaptureInfo(scene / "capture.json").pose_source, PoseSource::kOdometry);
}

TEST(RealData, TumFixtureImportsWithGroundTruthPoses) {
  TempDir dir;
  const fs::path capture = testing::TestDataDir() / "tum-fr1desk-3frames";
  const fs::path scene = Import(dir, capture);
  const std::vector<FrameRecord> frames = ReadFramesCsv(scene / "frames.csv");
  ASSERT_EQ(frames.size(), 3u);
  const std::vector<StampedPose> gt = ReadTumTrajectory(capture / "groundtruth.txt");
  const auto expected = InterpolatePose(gt, 1305031453.391690, 0.1);
  ASSERT_TRUE(expected);
  EXPECT_LT((frames[1].world_from_camera.translation - expected->translation).norm(), 1e-9);
  EXPECT_DOUBLE_EQ(frames[1].timestamp, 1305031453.391690);
  const CameraIntrinsics in = ReadCameraIntrinsics(scene / "camera_intrinsics.json");
  EXPECT_DOUBLE_EQ(in.color.fx, 517.3);
  EXPECT_TRUE(fs::exists(scene / "ground_truth" / "frames.csv"));
  // Depth factor 5000 -> millimetres.
  EXPECT_EQ(ReadCaptureInfo(scene / "capture.json").pose_source, PoseSource::kGroundTruth);
}

TEST(RealData, TumSharedExcerpt) {
  SL_REQUIRE_SHARED_DATA("tum-fr1desk-9frames");
  TempDir dir;
  const fs::path scene = Import(dir, testing::SharedRealDataDir() / "tum-fr1desk-9frames");
  EXPECT_EQ(ReadFramesCsv(scene / "frames.csv").size(), 9u);
}

TEST(RealData, TumWithoutPresetNeedsIntrinsics) {
  TempDir dir;
  testing::CopyTree(testing::TestDataDir() / "tum-fr1desk-3frames", dir / "sequence");
  const testing::CliResult r =
      RunCli({"import", (dir / "sequence").string(), "--out", (dir / "ds").string()});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--tum-preset"), std::string::npos) << r.err;
  EXPECT_EQ(RunCli({"import", (dir / "sequence").string(), "--out", (dir / "ds").string(),
                    "--tum-preset", "fr1"})
                .exit_code,
            0);
}

TEST(RealData, SevenScenesWithAndWithoutPoses) {
  SL_REQUIRE_SHARED_DATA("7scenes-redkitchen-tsdffusion");
  TempDir dir;
  const fs::path capture = testing::SharedRealDataDir() / "7scenes-redkitchen-tsdffusion";
  const fs::path scene = Import(dir, capture, {"--every", "10"});
  const std::vector<FrameRecord> frames = ReadFramesCsv(scene / "frames.csv");
  ASSERT_EQ(frames.size(), 30u);
  EXPECT_EQ(frames[3].frame, 30);
  std::vector<double> values;
  for (const std::string& f : SplitWhitespace(ReadTextFile(capture / "frame-000030.pose.txt"))) {
    values.push_back(*ParseDouble(f));
  }
  const Rigid3d pose = ParsePoseMatrix(values, "", "");
  EXPECT_LT((frames[3].world_from_camera.translation - pose.translation).norm(), 1e-9);
  EXPECT_DOUBLE_EQ(ReadCameraIntrinsics(scene / "camera_intrinsics.json").color.fx, 585.0);
  // --no-poses keeps the poses only as ground truth.
  TempDir dir2;
  const fs::path bare = Import(dir2, capture, {"--every", "10", "--no-poses"});
  EXPECT_EQ(ReadFramesCsv(bare / "frames.csv")[3].world_from_camera.translation.norm(), 0.0);
  EXPECT_EQ(ReadCaptureInfo(bare / "capture.json").pose_source, PoseSource::kNone);
  EXPECT_LT((ReadFramesCsv(bare / "ground_truth" / "frames.csv")[3].world_from_camera.translation -
             pose.translation)
                .norm(),
            1e-9);
}

TEST(RealData, Open3DFolderFixture) {
  TempDir dir;
  const fs::path scene = Import(dir, testing::TestDataDir() / "open3d-rgbd");
  const std::vector<FrameRecord> frames = ReadFramesCsv(scene / "frames.csv");
  ASSERT_EQ(frames.size(), 5u);
  const std::vector<Rigid3d> log =
      ReadTrajectoryLog(testing::TestDataDir() / "open3d-rgbd" / "trajectory.log");
  EXPECT_LT((frames[4].world_from_camera.translation - log[4].translation).norm(), 1e-12);
  EXPECT_DOUBLE_EQ(ReadCameraIntrinsics(scene / "camera_intrinsics.json").color.fx, 525.0);
}

void WriteText(const fs::path& path, const std::string& text) {
  fs::create_directories(path.parent_path());
  std::ofstream(path) << text;
}

// A SUN RGB-D folder of one 8x6 frame (stem 000007): a 10-degree camera tilt and one chair.
fs::path SunRgbdFolder(const TempDir& dir, const std::string& calib, const std::string& label) {
  const fs::path capture = dir / "sun";
  fs::create_directories(capture / "image");
  fs::create_directories(capture / "depth_derived");
  WriteJpeg(capture / "image" / "000007.jpg", cv::Mat(6, 8, CV_8UC3, cv::Scalar(40, 90, 160)), 90);
  WritePng(capture / "depth_derived" / "000007.png", cv::Mat(6, 8, CV_16UC1, cv::Scalar(2000)));
  WriteText(capture / "calib" / "000007.txt", calib);
  WriteText(capture / "label" / "000007.txt", label);
  return capture;
}

// Upright depth coordinates (x right, y forward, z up) from the camera's OpenCV axes, as the
// dataset defines them: Rtilt times (x, z, -y).
Eigen::Vector3d Upright(const Eigen::Matrix3d& tilt, const Eigen::Vector3d& cv) {
  return tilt * Eigen::Vector3d(cv.x(), cv.z(), -cv.y());
}

TEST(SunRgbdImport, BoxesAndUpGoToTheCameraFrameAndBadFilesAreNamed) {
  const Eigen::Matrix3d tilt =
      Eigen::AngleAxisd(10 * M_PI / 180, Eigen::Vector3d::UnitX()).matrix();
  std::string calib;
  for (int c = 0; c < 3; ++c)  // column-major
    for (int r = 0; r < 3; ++r) calib += FormatDouble(tilt(r, c)) + " ";
  calib += "\n5 0 0 0 5 0 4 3 1\n";
  const std::string chair = "chair 1 2 3 4 0.5 3.0 -0.2 0.3 0.4 0.45 0.6 0.8\n";
  TempDir dir;
  const fs::path capture = SunRgbdFolder(dir, calib, chair);
  const fs::path scene = Import(dir, capture);  // its only frame: no --frame needed
  const std::vector<FrameRecord> frames = ReadFramesCsv(scene / "frames.csv");
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_EQ(frames[0].frame, 7);
  EXPECT_EQ(frames[0].world_from_camera.translation.norm(), 0.0);
  EXPECT_EQ(ReadCaptureInfo(scene / "capture.json").source_format, "sunrgbd");
  EXPECT_DOUBLE_EQ(ReadCameraIntrinsics(scene / "camera_intrinsics.json").color.cx, 4.0);
  const nlohmann::json up_json = ReadJsonFile(scene / "ground_truth" / "up.json");
  const Eigen::Vector3d up(up_json["up"][0], up_json["up"][1], up_json["up"][2]);
  EXPECT_LT((Upright(tilt, up) - Eigen::Vector3d::UnitZ()).norm(), 1e-9);
  const Annotations truth = ReadAnnotations(scene / "ground_truth" / "boxes.json");
  ASSERT_EQ(truth.boxes.size(), 1u);
  EXPECT_EQ(truth.extra["class_names"], nlohmann::json::array({"chair"}));
  const OrientedBox& box = truth.boxes[0].box;
  EXPECT_LT((Upright(tilt, box.center) - Eigen::Vector3d(0.5, 3.0, -0.2)).norm(), 1e-9);
  EXPECT_LT((box.dimensions - Eigen::Vector3d(0.8, 0.9, 0.6)).norm(), 1e-9);  // 2 l, 2 h, 2 w
  EXPECT_LT((Upright(tilt, box.rotation * Eigen::Vector3d::UnitX()) - Eigen::Vector3d(0.6, 0.8, 0))
                .norm(),
            1e-9);  // the length along the heading
  EXPECT_LT((box.rotation * Eigen::Vector3d::UnitY() - up).norm(), 1e-9);  // the height along up

  // Bad input: one line naming the file, exit 2, no scene.
  auto fails = [](const fs::path& capture, const std::vector<std::string>& extra,
                  const std::string& names) {
    TempDir out;
    std::vector<std::string> args = {"import", capture.string(), "--out", (out / "ds").string()};
    args.insert(args.end(), extra.begin(), extra.end());
    const testing::CliResult r = RunCli(args);
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_NE(r.err.find(names), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_FALSE(fs::exists(out / "ds" / capture.filename())) << r.err;
  };
  TempDir short_calib;
  fails(SunRgbdFolder(short_calib, "1 0 0 0 1 0 0 0 1\n5 0 0 0 5 0 4 3\n", chair), {},
        "calib/000007.txt");
  TempDir bad_label;
  fails(SunRgbdFolder(bad_label, calib, "chair 1 2 3 4 0.5 3.0 -0.2 0.3 0.4 0.45 0.6\n"), {},
        "label/000007.txt");
  TempDir two;
  const fs::path both = SunRgbdFolder(two, calib, chair);
  WriteText(both / "calib" / "000008.txt", calib);
  fails(both, {}, "--frame");
  fails(both, {"--frame", "000008"}, "image/000008.jpg");
  fails(both, {"--frame", "000009"}, "calib");
}

TEST(RealData, SunRgbdFrameFusesWithItsHandMadeBoxesOnTheSurface) {
  SL_REQUIRE_SHARED_DATA("sunrgbd-mmdet3d-4frames");
  TempDir dir;
  const fs::path capture = testing::SharedRealDataDir() / "sunrgbd-mmdet3d-4frames";
  const testing::CliResult r =
      RunCli({"import", capture.string(), "--out", (dir / "ds").string(), "--frame", "000001"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const fs::path scene = dir / "ds" / "sunrgbd-mmdet3d-4frames-000001";
  const testing::CliResult fused = RunCli({"integrate", scene.string(), "--max-depth", "8", "-q"});
  ASSERT_EQ(fused.exit_code, 0) << fused.err;
  const Annotations truth = ReadAnnotations(scene / "ground_truth" / "boxes.json");
  ASSERT_EQ(truth.boxes.size(), 6u);  // bed, night stand, ottoman, dresser mirror, dresser, lamp
  EXPECT_EQ(truth.extra["class_names"][0], "bed");
  const Mesh mesh = ReadMesh(scene / "scene" / "integrated.ply");
  int holding = 0;  // the frames agree: the boxes hold their objects' surface
  for (const BoxAnnotation& b : truth.boxes) {
    int inside = 0;
    for (const Eigen::Vector3f& v : mesh.vertices) inside += b.box.Contains(v.cast<double>());
    holding += inside > 100;
  }
  EXPECT_GE(holding, 5);  // the lamp at the image's right edge has no depth
  // The camera looks 12 degrees down: up is -y of the camera turned by Rtilt.
  const nlohmann::json up = ReadJsonFile(scene / "ground_truth" / "up.json")["up"];
  EXPECT_NEAR(up[1].get<double>(), -0.97182, 1e-5);
}

}  // namespace
}  // namespace scenelabel

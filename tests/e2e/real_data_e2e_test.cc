// Imports of real captures: the fixtures in tests/data always, the larger excerpts in
// ../shared/data when present (skipped with a message otherwise).
#include <gtest/gtest.h>

#include "scenelabel/io/camera_intrinsics.h"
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

}  // namespace
}  // namespace scenelabel

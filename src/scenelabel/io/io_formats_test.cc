// Round-trip and malformed-input tests for the scene-format readers and writers.
#include <gtest/gtest.h>

#include <cmath>

#include "scenelabel/io/annotations.h"
#include "scenelabel/io/camera_intrinsics.h"
#include "scenelabel/io/json_util.h"
#include "scenelabel/io/label_files.h"
#include "scenelabel/io/poses.h"
#include "scenelabel/io/reports.h"
#include "scenelabel/io/scene_layout.h"
#include "scenelabel/io/stray_capture.h"
#include "scenelabel/util/error.h"
#include "testing/testing.h"

namespace scenelabel {
namespace {
namespace fs = std::filesystem;
using testing::TempDir;
using testing::WriteText;

// Expects `fn` to throw InputError whose message names `path` and contains `fragment`.
template <typename Fn>
void ExpectInputError(Fn fn, const fs::path& path, const std::string& fragment) {
  try {
    fn();
    ADD_FAILURE() << "no InputError for " << path;
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(path.string()), std::string::npos) << what;
    EXPECT_NE(what.find(fragment), std::string::npos) << what;
  }
}

TEST(CameraIntrinsics, ReadsStrayFixtureColumnMajor) {
  const CameraIntrinsics in = ReadCameraIntrinsics(
      testing::TestDataDir() / "stray-format-fixtures" / "cli-scene1" / "camera_intrinsics.json");
  EXPECT_EQ(in.color.width, 1920);
  EXPECT_EQ(in.color.height, 1440);
  EXPECT_DOUBLE_EQ(in.color.fx, 1454.5311);
  EXPECT_DOUBLE_EQ(in.color.cx, 941.04724);
  EXPECT_DOUBLE_EQ(in.color.cy, 732.42175);
  EXPECT_DOUBLE_EQ(in.depth_scale, 1000.0);
  EXPECT_DOUBLE_EQ(in.fps, 60.0);
}

TEST(CameraIntrinsics, RoundTripKeepsUnknownKeys) {
  TempDir dir;
  CameraIntrinsics in;
  in.color = {640, 480, 500.5, 501.25, 320.1, 240.2};
  in.depth_width = 256;
  in.depth_height = 192;
  in.fps = 30;
  in.extra["device"] = "iPhone";
  WriteCameraIntrinsics(dir / "c.json", in);
  const CameraIntrinsics out = ReadCameraIntrinsics(dir / "c.json");
  EXPECT_EQ(out.color.fy, 501.25);
  EXPECT_EQ(out.depth_width, 256);
  EXPECT_EQ(out.extra["device"], "iPhone");
  const nlohmann::json json = ReadJsonFile(dir / "c.json");
  EXPECT_EQ(json["intrinsic_matrix"][6], 320.1);  // column-major: cx is the 7th entry
}

TEST(CameraIntrinsics, MalformedFilesNameFileAndField) {
  TempDir dir;
  const fs::path p = dir / "camera_intrinsics.json";
  WriteText(p, R"({"intrinsic_matrix": [1,0,0,0,1,0,0,0], "width": 4, "height": 4})");
  ExpectInputError([&] { ReadCameraIntrinsics(p); }, p, "intrinsic_matrix");
  WriteText(p, R"({"intrinsic_matrix": [100,0,0,0,100,0,2,2,1], "height": 4})");
  ExpectInputError([&] { ReadCameraIntrinsics(p); }, p, "'width'");
  WriteText(p, R"({"intrinsic_matrix": [100,0,0,0,100,0,900,2,1], "width": 4, "height": 4})");
  ExpectInputError([&] { ReadCameraIntrinsics(p); }, p, "principal point");
  WriteText(p, R"({"intrinsic_matrix": )");
  ExpectInputError([&] { ReadCameraIntrinsics(p); }, p, "JSON");
  ExpectInputError([&] { ReadCameraIntrinsics(dir / "none.json"); }, dir / "none.json",
                   "not found");
}

TEST(FramesCsv, RoundTrip) {
  TempDir dir;
  std::vector<FrameRecord> frames;
  for (int i = 0; i < 5; ++i) {
    FrameRecord f;
    f.timestamp = 0.1 * i;
    f.frame = 3 * i;
    f.world_from_camera = Rigid3d(
        Eigen::Quaterniond(Eigen::AngleAxisd(0.3 * i, Eigen::Vector3d(1, 2, 3).normalized())),
        Eigen::Vector3d(i, -0.5 * i, 1e-3 * i));
    frames.push_back(f);
  }
  WriteFramesCsv(dir / "frames.csv", frames);
  EXPECT_EQ(testing::SourceDir().empty(), false);
  const std::vector<FrameRecord> back = ReadFramesCsv(dir / "frames.csv");
  ASSERT_EQ(back.size(), frames.size());
  for (size_t i = 0; i < frames.size(); ++i) {
    EXPECT_EQ(back[i].frame, frames[i].frame);
    EXPECT_EQ(back[i].timestamp, frames[i].timestamp);
    EXPECT_EQ(back[i].world_from_camera.translation, frames[i].world_from_camera.translation);
    EXPECT_LT(
        back[i].world_from_camera.rotation.angularDistance(frames[i].world_from_camera.rotation),
        1e-12);
  }
}

TEST(FramesCsv, RejectsBadHeaderNanAndNonUnitQuaternion) {
  TempDir dir;
  const fs::path p = dir / "frames.csv";
  WriteText(p, "t,frame,x,y,z,qx,qy,qz,qw\n");
  ExpectInputError([&] { ReadFramesCsv(p); }, p, "expected header");
  WriteText(p, "timestamp,frame,x,y,z,qx,qy,qz,qw\n0,000000,nan,0,0,0,0,0,1\n");
  ExpectInputError([&] { ReadFramesCsv(p); }, p, "line 2");
  WriteText(p, "timestamp,frame,x,y,z,qx,qy,qz,qw\n0,000000,0,0,0,0,0,0,2\n");
  ExpectInputError([&] { ReadFramesCsv(p); }, p, "unit quaternion");
  WriteText(p, "timestamp,frame,x,y,z,qx,qy,qz,qw\n0,000000,0,0,inf,0,0,0,1\n");
  ExpectInputError([&] { ReadFramesCsv(p); }, p, "finite");
  WriteText(p,
            "timestamp,frame,x,y,z,qx,qy,qz,qw\n0,000001,0,0,0,0,0,0,1\n0,000001,0,0,0,0,0,0,1\n");
  ExpectInputError([&] { ReadFramesCsv(p); }, p, "increasing");
  WriteText(p, "timestamp,frame,x,y,z,qx,qy,qz,qw\n0,000001,0,0,0,0,0,1\n");
  ExpectInputError([&] { ReadFramesCsv(p); }, p, "9 fields");
}

TEST(StrayOdometry, ReadsBothVersionsAndRoundTrips) {
  TempDir dir;
  const fs::path p = dir / "odometry.csv";
  WriteText(p,
            "timestamp, frame, x, y, z, qx, qy, qz, qw\n"
            "248630.569939083, 000000, 0.0, 0.0, 0.0, 0.7103584, -0.6931656, 0.08528535, "
            "0.08740069\n"
            "248630.58660725, 000001, 0.1, 0.0, 0.0, 0.7103584, -0.6931656, 0.08528535, "
            "0.08740069\n");
  std::vector<FrameRecord> rows = ReadStrayOdometry(p, 60);
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[1].frame, 1);
  EXPECT_DOUBLE_EQ(rows[1].timestamp, 248630.58660725);
  WriteText(p, "x, y, z, qx, qy, qz, qw\n0, 0, 0, 0, 0, 0, 1\n1, 0, 0, 0, 0, 0, 1\n");
  rows = ReadStrayOdometry(p, 10);
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_DOUBLE_EQ(rows[1].timestamp, 0.1);
  EXPECT_EQ(rows[1].world_from_camera.translation.x(), 1.0);
  WriteStrayOdometry(p, rows);
  EXPECT_EQ(ReadStrayOdometry(p, 10)[1].world_from_camera.translation.x(), 1.0);
  WriteText(p, "time, x, y\n");
  ExpectInputError([&] { ReadStrayOdometry(p, 60); }, p, "expected header");
}

TEST(TrajectoryLog, ReadsStrayFixtureAndRoundTrips) {
  const fs::path fixture =
      testing::TestDataDir() / "stray-format-fixtures" / "cli-scene1" / "scene" / "trajectory.log";
  const std::vector<Rigid3d> poses = ReadTrajectoryLog(fixture);
  EXPECT_EQ(poses.size(), 2u);
  EXPECT_NEAR(poses[1].translation.x(), 0.002136021, 1e-12);
  const std::vector<Rigid3d> big =
      ReadTrajectoryLog(testing::TestDataDir() / "stray-format-fixtures" /
                        "annotation-tool-dataset" / "scene" / "trajectory.log");
  EXPECT_EQ(big.size(), 474u);
  TempDir dir;
  WriteTrajectoryLog(dir / "t.log", big);
  const std::vector<Rigid3d> back = ReadTrajectoryLog(dir / "t.log");
  ASSERT_EQ(back.size(), big.size());
  for (size_t i = 0; i < big.size(); ++i) {
    EXPECT_LT((back[i].ToMatrix() - big[i].ToMatrix()).cwiseAbs().maxCoeff(), 1e-12);
  }
}

TEST(TrajectoryLog, RejectsTruncatedAndNonRotation) {
  TempDir dir;
  const fs::path p = dir / "trajectory.log";
  WriteText(p, "0 0 1\n1 0 0 0\n0 1 0 0\n");
  ExpectInputError([&] { ReadTrajectoryLog(p); }, p, "4 matrix rows");
  WriteText(p, "0 0 1\n2 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n");
  ExpectInputError([&] { ReadTrajectoryLog(p); }, p, "rotation");
  WriteText(p, "0 0 1\n1 0 0 nan\n0 1 0 0\n0 0 1 0\n0 0 0 1\n");
  ExpectInputError([&] { ReadTrajectoryLog(p); }, p, "finite");
}

TEST(TumTrajectory, InterpolatesBetweenSamples) {
  std::vector<StampedPose> poses(2);
  poses[0].timestamp = 1.0;
  poses[1].timestamp = 2.0;
  poses[1].world_from_camera.translation = Eigen::Vector3d(2, 0, 0);
  poses[1].world_from_camera.rotation =
      Eigen::Quaterniond(Eigen::AngleAxisd(1.0, Eigen::Vector3d::UnitZ()));
  const auto mid = InterpolatePose(poses, 1.25, 1.0);
  ASSERT_TRUE(mid);
  EXPECT_NEAR(mid->translation.x(), 0.5, 1e-12);
  EXPECT_NEAR(Eigen::AngleAxisd(mid->rotation).angle(), 0.25, 1e-12);
  EXPECT_FALSE(InterpolatePose(poses, 2.5, 1.0));
  EXPECT_FALSE(InterpolatePose(poses, 1.5, 0.5));
}

TEST(Annotations, ReadsBothDialectsAndKeepsUnknownFields) {
  const Annotations a = ReadAnnotations(testing::TestDataDir() / "stray-format-fixtures" /
                                        "stray-bottle" / "annotations.json");
  ASSERT_EQ(a.boxes.size(), 1u);
  EXPECT_EQ(a.boxes[0].class_id, 0);
  EXPECT_NEAR(a.boxes[0].box.dimensions.y(), 0.3016091585159302, 1e-15);
  TempDir dir;
  const fs::path p = dir / "annotations.json";
  WriteText(p, R"({"bounding_boxes": [{"class_id": 3, "position": [1, 2, 3],
      "orientation": {"w": 1, "x": 0, "y": 0, "z": 0}, "dimensions": [0.1, 0.2, 0.3],
      "note": "keep me"}], "keypoints": [{"instance_id": 2, "position": [0, 0, 1]}],
      "tool_version": 7})");
  Annotations b = ReadAnnotations(p);
  EXPECT_EQ(b.boxes[0].class_id, 3);
  EXPECT_EQ(b.keypoints[0].class_id, 2);
  b.boxes[0].box.center.x() = 5;
  WriteAnnotations(p, b);
  EXPECT_TRUE(fs::exists(dir / "annotations.json.bak"));
  const nlohmann::json json = ReadJsonFile(p);
  EXPECT_EQ(json["tool_version"], 7);
  EXPECT_EQ(json["bounding_boxes"][0]["note"], "keep me");
  EXPECT_EQ(json["bounding_boxes"][0]["class_id"], 3);
  EXPECT_EQ(json["bounding_boxes"][0]["instance_id"], 3);
  EXPECT_EQ(json["bounding_boxes"][0]["position"][0], 5.0);
  EXPECT_EQ(json["keypoints"][0]["class_id"], 2);
  EXPECT_TRUE(json["rectangles"].is_array());
  EXPECT_EQ(ReadAnnotations(p).boxes[0].box.center.x(), 5.0);
}

TEST(Annotations, RejectsBadBoxesAndNormalisesQuaternions) {
  TempDir dir;
  const fs::path p = dir / "annotations.json";
  WriteText(p, R"({"bounding_boxes": [{"class_id": 0, "position": [0, 0, 0],
      "dimensions": [0.1, 0, 0.3]}]})");
  ExpectInputError([&] { ReadAnnotations(p); }, p, "bounding_boxes[0].dimensions");
  WriteText(p, R"({"bounding_boxes": [{"position": [0, 0, 0], "dimensions": [1, 1, 1]}]})");
  ExpectInputError([&] { ReadAnnotations(p); }, p, "class_id");
  WriteText(
      p, R"({"bounding_boxes": [{"class_id": 0, "position": [0, 0], "dimensions": [1, 1, 1]}]})");
  ExpectInputError([&] { ReadAnnotations(p); }, p, "position");
  WriteText(p, R"({"bounding_boxes": [{"class_id": 0, "position": [0, 0, 0],
      "orientation": {"w": 2, "x": 0, "y": 0, "z": 0}, "dimensions": [1, 1, 1]}]})");
  EXPECT_NEAR(ReadAnnotations(p).boxes[0].box.rotation.norm(), 1.0, 1e-12);
}

TEST(Annotations, ProposalsRoundTripApartFromTheBoxes) {
  TempDir dir;
  const fs::path p = dir / "annotations.json";
  WriteText(p, R"({"bounding_boxes": [], "proposals": [{"class_id": 2, "position": [1, 2, 3],
      "orientation": {"w": 1, "x": 0, "y": 0, "z": 0}, "dimensions": [0.1, 0.2, 0.3],
      "score": 0.75, "note": "kept"}]})");
  Annotations a = ReadAnnotations(p);
  EXPECT_TRUE(a.boxes.empty());  // label reads boxes only: a proposal is not a label
  ASSERT_EQ(a.proposals.size(), 1u);
  EXPECT_EQ(a.proposals[0].box.class_id, 2);
  EXPECT_DOUBLE_EQ(a.proposals[0].score, 0.75);
  EXPECT_FALSE(a.proposals[0].box.extra.contains("score"));
  EXPECT_FALSE(a.extra.contains("proposals"));
  WriteAnnotations(p, a);
  nlohmann::json json = ReadJsonFile(p);
  EXPECT_EQ(json["proposals"][0]["score"], 0.75);
  EXPECT_EQ(json["proposals"][0]["note"], "kept");
  EXPECT_EQ(json["proposals"][0]["instance_id"], 2);
  EXPECT_TRUE(json["bounding_boxes"].empty());
  a.proposals.clear();  // none: the key is left out, as Stray's files have it
  WriteAnnotations(p, a);
  EXPECT_FALSE(ReadJsonFile(p).contains("proposals"));
  WriteText(p, R"({"proposals": [{"class_id": 0, "position": [0, 0, 0], "dimensions": [1, 1, 1],
      "score": 1.5}]})");
  ExpectInputError([&] { ReadAnnotations(p); }, p, "proposals[0].score");
  WriteText(p,
            R"({"proposals": [{"class_id": 0, "position": [0, 0, 0], "dimensions": [1, 1, 1]}]})");
  ExpectInputError([&] { ReadAnnotations(p); }, p, "score");
}

TEST(Metadata, RoundTripWritesBothKeys) {
  TempDir dir;
  const fs::path p = dir / "metadata.json";
  WriteText(p, R"({"num_classes": 2, "instances": [{"instance_id": 0, "name": "Wine Bottle",
      "size": [0.075, 0.075, 0.292]}, {"class_id": 1, "name": "Mug"}], "owner": "me"})");
  DatasetMetadata m = ReadMetadata(p);
  ASSERT_EQ(m.classes.size(), 2u);
  EXPECT_EQ(m.Find(0)->name, "Wine Bottle");
  EXPECT_EQ(m.Find(1)->name, "Mug");
  WriteMetadata(p, m);
  const nlohmann::json json = ReadJsonFile(p);
  EXPECT_EQ(json["owner"], "me");
  EXPECT_EQ(json["instances"][1]["instance_id"], 1);
  EXPECT_EQ(json["instances"][1]["class_id"], 1);
  WriteText(p, R"({"instances": [{"class_id": 1}, {"class_id": 1}]})");
  ExpectInputError([&] { ReadMetadata(p); }, p, "twice");
}

TEST(CameraMatrixCsv, ReadsStrayFileAndRejectsNon3x3) {
  TempDir dir;
  const fs::path p = dir / "camera_matrix.csv";
  WriteText(p, "1327.616, 0.0, 969.81036\n0.0, 1327.616, 715.57684\n0.0, 0.0, 1.0");
  const Eigen::Matrix3d k = ReadCameraMatrixCsv(p);
  EXPECT_DOUBLE_EQ(k(0, 2), 969.81036);
  WriteCameraMatrixCsv(p, k);
  EXPECT_EQ(ReadCameraMatrixCsv(p), k);
  WriteText(p, "1, 0, 1\n0, 1, 1\n");
  ExpectInputError([&] { ReadCameraMatrixCsv(p); }, p, "3x3");
  WriteText(p, "1, 0, 1, 4\n0, 1, 1\n0, 0, 1\n");
  ExpectInputError([&] { ReadCameraMatrixCsv(p); }, p, "3x3");
}

TEST(CaptureInfo, RoundTrip) {
  TempDir dir;
  CaptureInfo info;
  info.source_format = "tum";
  info.pose_source = PoseSource::kGroundTruth;
  info.every = 3;
  WriteCaptureInfo(dir / "capture.json", info);
  const CaptureInfo back = ReadCaptureInfo(dir / "capture.json");
  EXPECT_EQ(back.source_format, "tum");
  EXPECT_EQ(back.pose_source, PoseSource::kGroundTruth);
  EXPECT_EQ(back.every, 3);
}

TEST(Json, NumberTooLargeForADoubleNamesTheFile) {
  TempDir dir;
  const fs::path p = dir / "metadata.json";
  WriteText(p, R"({"classes": [{"id": 0, "name": "box", "size": [1e400, 1, 1]}]})");
  ExpectInputError([&] { ReadMetadata(p); }, p, "out of range");
  const fs::path a = dir / "annotations.json";
  WriteText(a, R"({"bounding_boxes": [{"position": [1e400, 0, 0]}]})");
  ExpectInputError([&] { ReadAnnotations(a); }, a, "out of range");
}

TEST(ScenesIn, LeftoverStagingFoldersAreNotScenes) {
  TempDir dir;
  for (const char* name : {"a", ".a.partial-12-34", ".b.old-5-6", "b"}) {
    fs::create_directories(dir / name);
    WriteText(dir / name / "frames.csv", "");
  }
  const std::vector<fs::path> scenes = ScenesIn(dir.path());
  ASSERT_EQ(scenes.size(), 2u);
  EXPECT_EQ(scenes[0].filename(), "a");
  EXPECT_EQ(scenes[1].filename(), "b");
}

TEST(Reports, MalformedIntegrateReportNamesItselfInsteadOfDroppingTheFilter) {
  TempDir dir;
  const fs::path p = dir / "integrate_report.json";
  EXPECT_TRUE(ReadFrameFitness(p, 3).empty());  // no report: no filter
  WriteText(p, R"({"per_frame": [{"used": true, "fitness": 0.9}, {"used": false}, {}]})");
  const std::vector<double> f = ReadFrameFitness(p, 3);
  ASSERT_EQ(f.size(), 3u);
  EXPECT_EQ(f[0], 0.9);
  EXPECT_EQ(f[1], -1.0);
  EXPECT_EQ(f[2], 1.0);
  ExpectInputError([&] { ReadFrameFitness(p, 4); }, p, "4 entries");
  WriteText(p, R"({"frames": 3})");
  ExpectInputError([&] { ReadFrameFitness(p, 3); }, p, "per_frame");
  WriteText(p, R"({"per_frame": [{"fitness": "high"}]})");
  ExpectInputError([&] { ReadFrameFitness(p, 1); }, p, "fitness");
}

TEST(LabelFiles, MalformedRowsNameFileAndLine) {
  TempDir dir;
  const fs::path p = dir / "000001.csv";
  WriteText(p, Bbox3dHeader() + "\n0,1,nan,0,1,0,0,0,1,1,1,1" + std::string(16, ',') + "\n");
  ExpectInputError([&] { ReadBbox3dCsv(p); }, p, "line 2");
  WriteText(p,
            Bbox3dHeader() + "\n99999999999,1,0,0,1,0,0,0,1,1,1,1" + std::string(16, ',') + "\n");
  ExpectInputError([&] { ReadBbox3dCsv(p); }, p, "instance");
  WriteText(p, Bbox3dHeader() + "\n0,1,0,0,1,0,0,0,0,1,1,1" + std::string(16, ',') + "\n");
  ExpectInputError([&] { ReadBbox3dCsv(p); }, p, "quaternion");
  fs::create_directories(dir / "labels" / "instance");
  WriteText(dir / "labels" / "instance" / "frame.png", "");
  ExpectInputError([&] { LabelledFrames(dir / "labels"); },
                   dir / "labels" / "instance" / "frame.png", "frame number");
}

}  // namespace
}  // namespace scenelabel

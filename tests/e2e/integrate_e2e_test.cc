// End-to-end tests of `scenelabel integrate` and `eval`: pose accuracy and mesh accuracy on a
// synthetic capture with exact ground truth, depth-only and pose-less scenes, and the bad-input
// cases of the reconstruction issue (clear error or counted skip, nothing half-written in scene/).
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "scenelabel/io/camera_intrinsics.h"
#include "scenelabel/io/image_io.h"
#include "scenelabel/io/ply_io.h"
#include "scenelabel/io/poses.h"
#include "scenelabel/io/scene_layout.h"
#include "scenelabel/recon/mesh_metrics.h"
#include "scenelabel/recon/scene_frames.h"
#include "scenelabel/recon/trajectory_metrics.h"
#include "scenelabel/util/text.h"
#include "testing/testing.h"

namespace scenelabel {
namespace {
namespace fs = std::filesystem;
using testing::CliResult;
using testing::RunCli;
using testing::TempDir;

nlohmann::json ReadJson(const fs::path& path) { return nlohmann::json::parse(ReadTextFile(path)); }

// The captures are synthesized once per test process, when a test first asks for them: a
// 300-frame one (default noise and drift, 256x192 depth, small colour for speed) for accuracy, and
// a 20-frame one for the bad-input and bookkeeping cases.
class IntegrateE2E : public ::testing::Test {
 protected:
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  static const fs::path& Dir() {
    if (!dir_) dir_ = new TempDir();
    return dir_->path();
  }
  // Runs `runs` once per process (and once per binary across processes: RunCliCached).
  static void Once(bool* done, std::string* error,
                   const std::vector<std::vector<std::string>>& runs) {
    if (*done) return;
    *done = true;
    *error = testing::RunCliCached(Dir(), runs);
  }
  fs::path BigScene() {
    Once(&big_done_, &big_error_,
         {{"synth", "@DIR@/cap", "--seed", "5", "--frames", "300", "--width", "320", "--height",
           "240", "-q"},
          {"import", "@DIR@/cap", "--out", "@DIR@/ds", "-q"}});
    EXPECT_TRUE(big_error_.empty()) << big_error_;
    return Dir() / "ds" / "cap";
  }
  fs::path TinyCapture() {
    Once(&tiny_done_, &tiny_error_,
         {{"synth", "@DIR@/tiny", "--seed", "2", "--frames", "20", "--width", "160", "--height",
           "120", "--depth-width", "128", "--depth-height", "96", "-q"}});
    EXPECT_TRUE(tiny_error_.empty()) << tiny_error_;
    return Dir() / "tiny";
  }

  // A fresh copy of the imported 300-frame scene that a test may change.
  fs::path CopyScene(const std::string& name) {
    const fs::path to = work_.path() / name;
    testing::CopyTree(BigScene(), to);
    fs::remove_all(to / "scene");
    return to;
  }
  fs::path ImportTiny(const std::string& name, std::vector<std::string> extra = {}) {
    std::vector<std::string> args = {"import", TinyCapture().string(), "--out",
                                     (work_.path() / name).string(), "-q"};
    args.insert(args.end(), extra.begin(), extra.end());
    const CliResult r = RunCli(args);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return work_.path() / name / "tiny";
  }
  // integrate must fail with exit 2, a last line naming `file`, and leave no scene/ behind.
  void ExpectBadInput(const fs::path& scene, const fs::path& file, const std::string& fragment,
                      std::vector<std::string> extra = {}) {
    std::vector<std::string> args = {"integrate", scene.string()};
    args.insert(args.end(), extra.begin(), extra.end());
    testing::ExpectInputError(RunCli(args), file.string(), fragment);
    EXPECT_FALSE(fs::exists(scene / "scene")) << "integrate left scene/ behind";
    for (const auto& entry : fs::directory_iterator(scene)) {
      EXPECT_EQ(entry.path().filename().string().find(".scene.partial"), std::string::npos);
    }
  }

  static TempDir* dir_;
  static bool big_done_, tiny_done_;
  static std::string big_error_, tiny_error_;
  TempDir work_;
};
TempDir* IntegrateE2E::dir_ = nullptr;
bool IntegrateE2E::big_done_ = false;
bool IntegrateE2E::tiny_done_ = false;
std::string IntegrateE2E::big_error_;
std::string IntegrateE2E::tiny_error_;

// The accuracy cases (300 frames each): in `make test`, not in the sanitizer suite, which would
// take tens of minutes over them (see Makefile).
using IntegrateAccuracyE2E = IntegrateE2E;

// The odometry relocalises half-way: every pose from frame 150 on moves 2.7 cm at once. The frames
// around the jump stay where they were (without the jump rule, 1.8 cm off: they took a share of
// the keyframes' correction across it).
TEST_F(IntegrateAccuracyE2E, AnOdometryJumpIsNotSpreadOverTheFramesAroundIt) {
  const fs::path scene = CopyScene("jump");
  const SceneLayout layout(scene);
  std::vector<FrameRecord> records = ReadFramesCsv(layout.FramesCsv());
  ASSERT_EQ(records.size(), 300u);
  for (size_t i = 150; i < records.size(); ++i)
    records[i].world_from_camera.translation += Eigen::Vector3d(0.025, 0.0, -0.01);
  WriteFramesCsv(layout.FramesCsv(), records);
  const CliResult r = RunCli({"integrate", scene.string(), "-q"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const TrajectoryMetrics m =
      EvaluateTrajectory(ReadTrajectory(scene), ReadTrajectory(layout.GroundTruthFrames()));
  EXPECT_EQ(m.matched, 300);
  EXPECT_LT(m.ate_rmse_m, 0.003);
  EXPECT_LT(m.ate_max_m, 0.005);
  std::printf("ATE with a 2.7 cm jump %.2f cm, largest error %.2f cm\n", 100 * m.ate_rmse_m,
              100 * m.ate_max_m);
}

TEST_F(IntegrateAccuracyE2E, RefinedPosesBeatOdometryAndMeshIsAccurate) {
  const fs::path scene = CopyScene("refine");
  const CliResult r = RunCli({"integrate", scene.string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const SceneLayout layout(scene);
  ASSERT_TRUE(fs::exists(layout.TrajectoryLog()));
  ASSERT_TRUE(fs::exists(layout.IntegratedMesh()));
  ASSERT_TRUE(fs::exists(layout.Cloud()));

  // Poses: ATE <= 1 cm in the scene frame, and at most half of the odometry's.
  const Trajectory truth = ReadTrajectory(layout.GroundTruthFrames());
  const TrajectoryMetrics refined = EvaluateTrajectory(ReadTrajectory(scene), truth);
  const TrajectoryMetrics odometry = EvaluateTrajectory(ReadTrajectory(layout.FramesCsv()), truth);
  EXPECT_EQ(refined.matched, 300);
  EXPECT_EQ(refined.association, "frame");
  EXPECT_LT(refined.ate_rmse_m, 0.01);
  EXPECT_LT(refined.ate_rmse_m, 0.5 * odometry.ate_rmse_m);
  std::printf("ATE refined %.2f cm, odometry %.2f cm\n", 100 * refined.ate_rmse_m,
              100 * odometry.ate_rmse_m);

  // World-frame contract: frame 0 keeps its pose; gravity stays +y up.
  const std::vector<Rigid3d> poses = ReadTrajectoryLog(layout.TrajectoryLog());
  const std::vector<FrameRecord> input = ReadFramesCsv(layout.FramesCsv());
  ASSERT_EQ(poses.size(), input.size());
  EXPECT_LT((poses[0].translation - input[0].world_from_camera.translation).norm(), 1e-6);
  EXPECT_LT(RotationAngle(poses[0].rotation, input[0].world_from_camera.rotation), 1e-6);
  for (size_t i = 0; i < poses.size(); ++i) {
    const Eigen::Vector3d up = poses[i].rotation.conjugate() * Eigen::Vector3d::UnitY();
    const Eigen::Vector3d true_up =
        truth.poses[i].world_from_camera.rotation.conjugate() * Eigen::Vector3d::UnitY();
    EXPECT_LT(std::acos(std::min(1.0, up.dot(true_up))), 0.3 * M_PI / 180) << i;
  }

  // Mesh: binary PLY with colours and normals; accuracy <= 1.5 voxels (1.5 cm).
  const Mesh mesh = ReadMesh(layout.IntegratedMesh());
  EXPECT_TRUE(mesh.HasColors());
  EXPECT_TRUE(mesh.HasNormals());
  const Mesh reference = ReadMesh(layout.GroundTruthDir() / "scene.ply");
  std::vector<Rigid3d> true_poses;
  for (size_t i = 0; i < truth.poses.size(); i += 10)
    true_poses.push_back(truth.poses[i].world_from_camera);
  const MeshMetrics m = EvaluateMesh(
      mesh, reference, 0.02, ReadCameraIntrinsics(layout.Intrinsics()).DepthCamera(), true_poses);
  EXPECT_LT(m.accuracy_mean_m, 0.015);
  EXPECT_GT(m.completeness, 0.9);
  std::printf("mesh accuracy %.2f mm, completeness %.1f %%\n", 1000 * m.accuracy_mean_m,
              100 * m.completeness);

  // eval mesh on the scene folder (the demo's step 5) prints the same accuracy.
  const CliResult em = RunCli({"eval", "mesh", scene.string()});
  ASSERT_EQ(em.exit_code, 0) << em.err;
  double printed_mm = -1;
  const size_t at = em.out.find("accuracy");
  ASSERT_NE(at, std::string::npos) << em.out;
  ASSERT_EQ(std::sscanf(em.out.c_str() + at, "accuracy %lf mm mean", &printed_mm), 1) << em.out;
  EXPECT_NEAR(printed_mm, 1000 * m.accuracy_mean_m, 0.01);
  EXPECT_NE(em.out.find("completeness"), std::string::npos) << em.out;

  // The report: keyframes, accepted loop closures, a score for every frame, times per stage.
  const nlohmann::json report = ReadJson(scene / "scene" / "integrate_report.json");
  EXPECT_EQ(report["poses"]["mode"], "refine");
  EXPECT_EQ(report["poses"]["registration"], "rgbd-hybrid");
  EXPECT_GT(report["poses"]["keyframes"].size(), 10u);
  EXPECT_GT(report["poses"]["loop_closures"]["accepted"].get<int>(), 10);
  EXPECT_EQ(report["frames"]["total"], 300);
  EXPECT_EQ(report["frames"]["fused"], 300);
  EXPECT_EQ(report["per_frame"].size(), 300u);
  int scored = 0;
  for (const auto& f : report["per_frame"]) scored += f.contains("fitness");
  EXPECT_GT(scored, 290);
  for (const char* stage : {"registration", "pose_graph", "fusion", "mesh", "total"})
    EXPECT_TRUE(report["seconds"].contains(stage)) << stage;

  // eval trajectory prints the same figure.
  const CliResult e =
      RunCli({"eval", "trajectory", scene.string(), layout.GroundTruthFrames().string(), "--json"});
  ASSERT_EQ(e.exit_code, 0) << e.err;
  const nlohmann::json j = nlohmann::json::parse(e.out);
  EXPECT_NEAR(j["ate_rmse_m"].get<double>(), refined.ate_rmse_m, 1e-5);
}

TEST_F(IntegrateE2E, EdgeFilterAutoTrustsTheHighConfidenceMap) {
  // synth marks the mixed pixels on occluding edges low-confidence, as ARKit does.
  const fs::path scene = ImportTiny("edges");
  const auto valid = [&](EdgeFilter filter, int confidence) {
    FrameLoadOptions o;
    o.edge_filter = filter;
    o.confidence_threshold = confidence;
    return cv::countNonZero(SceneFrames(scene, o).LoadDepth(5) > 0);
  };
  const int off = valid(EdgeFilter::kOff, 2), on = valid(EdgeFilter::kOn, 2);
  EXPECT_LT(on, off);  // the scene has depth edges that survive the confidence map
  EXPECT_EQ(valid(EdgeFilter::kAuto, 2), off);
  // Below the high-confidence threshold, the flying pixels are back: auto filters them.
  EXPECT_EQ(valid(EdgeFilter::kAuto, 1), valid(EdgeFilter::kOn, 1));
  EXPECT_GT(valid(EdgeFilter::kOff, 1), valid(EdgeFilter::kAuto, 1));
  EXPECT_EQ(ParseEdgeFilter("off"), EdgeFilter::kOff);
  EXPECT_THROW(ParseEdgeFilter("sometimes"), OptionError);
}

TEST_F(IntegrateE2E, SkipMappingKeepsFramesCsvPoses) {
  const fs::path scene = ImportTiny("keep");
  const CliResult r = RunCli({"integrate", scene.string(), "--skip-mapping", "-q"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::vector<Rigid3d> poses = ReadTrajectoryLog(scene / "scene" / "trajectory.log");
  const std::vector<FrameRecord> input = ReadFramesCsv(scene / "frames.csv");
  ASSERT_EQ(poses.size(), input.size());
  for (size_t i = 0; i < poses.size(); ++i)
    EXPECT_LT((poses[i].translation - input[i].world_from_camera.translation).norm(), 1e-6);
  const nlohmann::json report = ReadJson(scene / "scene" / "integrate_report.json");
  EXPECT_EQ(report["poses"]["refined"], false);
}

TEST_F(IntegrateAccuracyE2E, DepthOnlySceneRefinesWithIcp) {
  // The capture without rgb.mp4 imports as a depth-only scene.
  const fs::path capture = work_.path() / "nocolor";
  BigScene();
  testing::CopyTree(Dir() / "cap", capture);
  fs::remove(capture / "rgb.mp4");
  CliResult r = RunCli({"import", capture.string(), "--out", (work_.path() / "ds").string(), "-q"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const fs::path scene = work_.path() / "ds" / "nocolor";
  // Without rgb.mp4 the importer takes camera_matrix.csv to be for Stray's 1920x1440 colour; this
  // capture's colour was 320x240, so give the scene its true intrinsics.
  fs::copy_file(BigScene() / "camera_intrinsics.json", scene / "camera_intrinsics.json",
                fs::copy_options::overwrite_existing);
  r = RunCli({"integrate", scene.string(), "-q"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json report = ReadJson(scene / "scene" / "integrate_report.json");
  EXPECT_EQ(report["poses"]["registration"], "icp");
  const Trajectory truth = ReadTrajectory(scene / "ground_truth" / "frames.csv");
  const double refined = EvaluateTrajectory(ReadTrajectory(scene), truth).ate_rmse_m;
  const double odometry =
      EvaluateTrajectory(ReadTrajectory(scene / "frames.csv"), truth).ate_rmse_m;
  EXPECT_LT(refined, 0.01);
  EXPECT_LT(refined, 0.5 * odometry);
  std::printf("depth-only ATE refined %.2f cm, odometry %.2f cm\n", 100 * refined, 100 * odometry);
  EXPECT_FALSE(ReadMesh(scene / "scene" / "integrated.ply").triangles.empty());
}

TEST_F(IntegrateAccuracyE2E, SceneWithoutPosesIsTracked) {
  BigScene();
  const fs::path capture = Dir() / "cap";
  const fs::path ds = work_.path() / "ds";
  CliResult r = RunCli({"import", capture.string(), "--out", ds.string(), "--no-poses", "-q"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = RunCli({"integrate", (ds / "cap").string(), "-q"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json report = ReadJson(ds / "cap" / "scene" / "integrate_report.json");
  EXPECT_EQ(report["poses"]["mode"], "slam");
  // The world is the first camera; compare after a rigid fit.
  const TrajectoryMetrics m = EvaluateTrajectory(
      ReadTrajectory(ds / "cap"), ReadTrajectory(ds / "cap" / "ground_truth" / "frames.csv"));
  EXPECT_LT(m.ate_rigid_rmse_m, 0.02);
  std::printf("tracked ATE after rigid fit %.2f cm\n", 100 * m.ate_rigid_rmse_m);
}

TEST_F(IntegrateE2E, ReintegrationReplacesSceneFolderAtomically) {
  const fs::path scene = ImportTiny("re");
  ASSERT_EQ(RunCli({"integrate", scene.string(), "-q"}).exit_code, 0);
  const nlohmann::json first = ReadJson(scene / "scene" / "integrate_report.json");
  EXPECT_DOUBLE_EQ(first["fusion"]["behind_m"].get<double>(),
                   first["fusion"]["truncation_m"].get<double>());  // the default band
  testing::WriteText(scene / "scene" / "stale.txt", "old");
  ASSERT_EQ(RunCli({"integrate", scene.string(), "-q", "--voxel-size", "0.02", "--behind", "2"})
                .exit_code,
            0);
  EXPECT_FALSE(fs::exists(scene / "scene" / "stale.txt"));
  const nlohmann::json report = ReadJson(scene / "scene" / "integrate_report.json");
  EXPECT_DOUBLE_EQ(report["fusion"]["voxel_size_m"].get<double>(), 0.02);
  EXPECT_DOUBLE_EQ(report["fusion"]["truncation_m"].get<double>(), 0.08);
  EXPECT_DOUBLE_EQ(report["fusion"]["behind_m"].get<double>(), 0.04);
}

TEST_F(IntegrateE2E, FrameWithEmptyDepthIsSkippedAndCounted) {
  const fs::path scene = ImportTiny("zero");
  const fs::path depth = scene / "depth" / "000007.png";
  const cv::Mat d = ReadDepthPng(depth);
  WritePng(depth, cv::Mat::zeros(d.size(), CV_16UC1));
  const CliResult r = RunCli({"integrate", scene.string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("000007.png"), std::string::npos) << r.err;
  const nlohmann::json report = ReadJson(scene / "scene" / "integrate_report.json");
  EXPECT_EQ(report["frames"]["dropped"], 1);
  EXPECT_EQ(report["frames"]["dropped_frames"][0]["frame"], 7);
  EXPECT_EQ(report["frames"]["fused"], 19);
  // trajectory.log still has one pose per colour frame.
  EXPECT_EQ(ReadTrajectoryLog(scene / "scene" / "trajectory.log").size(), 20u);
}

TEST_F(IntegrateE2E, BadInputGivesOneLineAndNoSceneFolder) {
  {
    const fs::path scene = ImportTiny("nodepth");
    fs::remove_all(scene / "depth");
    ExpectBadInput(scene, scene / "depth", "depth");
  }
  {
    const fs::path scene = ImportTiny("nan");
    std::string csv = ReadTextFile(scene / "frames.csv");
    const size_t line = csv.find('\n', csv.find('\n') + 1);  // end of the first data row
    const size_t comma = csv.rfind(',', line);
    csv.replace(comma + 1, line - comma - 1, "nan");
    testing::WriteText(scene / "frames.csv", csv);
    ExpectBadInput(scene, scene / "frames.csv", "");
  }
  {
    const fs::path scene = ImportTiny("nointrinsics");
    fs::remove(scene / "camera_intrinsics.json");
    ExpectBadInput(scene, scene / "camera_intrinsics.json", "not found");
  }
  {
    const fs::path scene = ImportTiny("missingframe");
    fs::remove(scene / "depth" / "000003.png");
    ExpectBadInput(scene, scene / "depth", "missing 000003.png");
  }
  {
    const fs::path scene = ImportTiny("wrongsize");
    WritePng(scene / "depth" / "000000.png", cv::Mat::zeros(10, 10, CV_16UC1));
    ExpectBadInput(scene, scene / "depth" / "000000.png", "expected a 128x96");
  }
  {
    const fs::path scene = ImportTiny("allzero");
    for (const auto& entry : fs::directory_iterator(scene / "depth"))
      WritePng(entry.path(), cv::Mat::zeros(96, 128, CV_16UC1));
    ExpectBadInput(scene, scene / "depth", "valid depth");
  }
  {
    const fs::path scene = ImportTiny("options");
    ExpectBadInput(scene, "--voxel-size", "expected", {"--voxel-size", "0"});
    // A nested field of the core's options (mapping.keyframe_translation_m) named by its flag.
    ExpectBadInput(scene, "--keyframe-distance", "expected", {"--keyframe-distance", "-1"});
    ExpectBadInput(scene, "--poses", "expected auto", {"--poses", "magic"});
    ExpectBadInput(scene, "--odometry-jump", "expected", {"--odometry-jump", "-0.01"});
    ExpectBadInput(scene, "--loop-max-rotation", "expected", {"--loop-max-rotation", "0"});
    ExpectBadInput(scene, "--wide-loops", "expected", {"--wide-loops", "-1"});
    // Behind the surface: 0 (the truncation) or 1 voxel up to the truncation.
    ExpectBadInput(scene, "--behind", "expected", {"--behind", "0.5"});
    ExpectBadInput(scene, "--behind", "expected", {"--behind", "5", "--truncation", "4"});
  }
  {
    const fs::path scene = ImportTiny("nopose", {"--no-poses"});
    ExpectBadInput(scene, scene / "frames.csv", "--poses slam", {"--poses", "refine"});
  }
}

TEST_F(IntegrateE2E, FailedReintegrationKeepsThePreviousScene) {
  const fs::path scene = ImportTiny("keepold");
  ASSERT_EQ(RunCli({"integrate", scene.string(), "-q"}).exit_code, 0);
  const std::string before = ReadTextFile(scene / "scene" / "trajectory.log");
  fs::remove(scene / "depth" / "000004.png");
  EXPECT_EQ(RunCli({"integrate", scene.string(), "-q"}).exit_code, 2);
  EXPECT_EQ(ReadTextFile(scene / "scene" / "trajectory.log"), before);
}

}  // namespace
}  // namespace scenelabel

// `integrate` on real captures: the TUM fixture of tests/data, and from ../shared/data (skipped
// with a message when absent) 7-Scenes tracked without its poses, TUM fr1/desk, and the depth-only
// Stray capture.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "scenelabel/io/ply_io.h"
#include "scenelabel/recon/integrate.h"
#include "scenelabel/recon/trajectory_metrics.h"
#include "scenelabel/util/text.h"
#include "testing/testing.h"

namespace scenelabel {
namespace {
namespace fs = std::filesystem;
using testing::RunCli;
using testing::TempDir;

// Integrated at 1 cm unless `integrate_extra` says otherwise (the tests of poses need no finer
// mesh).
fs::path ImportAndIntegrate(const TempDir& dir, const fs::path& capture,
                            std::vector<std::string> import_extra = {},
                            std::vector<std::string> integrate_extra = {"--voxel-size", "0.01"}) {
  std::vector<std::string> args = {"import", capture.string(), "--out", (dir / "ds").string(),
                                   "-q"};
  args.insert(args.end(), import_extra.begin(), import_extra.end());
  testing::CliResult r = RunCli(args);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  const fs::path scene = dir / "ds" / capture.filename();
  std::vector<std::string> integrate = {"integrate", scene.string(), "-q"};
  integrate.insert(integrate.end(), integrate_extra.begin(), integrate_extra.end());
  r = RunCli(integrate);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  return scene;
}

nlohmann::json Report(const fs::path& scene) {
  return nlohmann::json::parse(ReadTextFile(scene / "scene" / "integrate_report.json"));
}

// integrate without --voxel-size on a close-range 640x480 scan picks its voxels from the depth.
TEST(RealRecon, TumFixtureIntegratesAtVoxelsFromItsDepth) {
  TempDir dir;
  const fs::path scene = ImportAndIntegrate(dir, testing::TestDataDir() / "tum-fr1desk-3frames",
                                            {"--tum-preset", "fr1"}, {"--poses", "keep"});
  const nlohmann::json fusion = Report(scene)["fusion"];
  const double median = fusion["voxel_size_from"]["median_depth_m"].get<double>();
  EXPECT_GT(median, 0.8);
  EXPECT_LT(median, 1.5);
  EXPECT_DOUBLE_EQ(fusion["voxel_size_m"].get<double>(), VoxelSizeForDepth(median, 517.3));
  EXPECT_LT(fusion["voxel_size_m"].get<double>(), 0.006);
  EXPECT_EQ(fusion["edge_filter"], "on");  // integrate's default
}

TEST(RealRecon, SevenScenesTrackedWithoutItsPosesWithin3cm) {
  SL_REQUIRE_SHARED_DATA("7scenes-redkitchen-tsdffusion");
  TempDir dir;
  const fs::path scene = ImportAndIntegrate(
      dir, testing::SharedRealDataDir() / "7scenes-redkitchen-tsdffusion", {"--no-poses"});
  EXPECT_EQ(Report(scene)["poses"]["mode"], "slam");
  // Depth and colour of 7-Scenes are not registered: geometry only.
  EXPECT_EQ(Report(scene)["poses"]["registration"], "icp");
  const TrajectoryMetrics m = EvaluateTrajectory(
      ReadTrajectory(scene), ReadTrajectory(scene / "ground_truth" / "frames.csv"));
  EXPECT_EQ(m.matched, 300);
  // The scene's world is its first camera, the provided poses' is KinectFusion's: rigid fit.
  EXPECT_LT(m.ate_rigid_rmse_m, 0.03);
  std::printf("7-Scenes ATE %.2f cm after a rigid fit\n", 100 * m.ate_rigid_rmse_m);
}

TEST(RealRecon, TumFr1DeskRuns) {
  SL_REQUIRE_SHARED_DATA("tum-fr1desk-9frames");
  TempDir dir;
  const fs::path scene =
      ImportAndIntegrate(dir, testing::SharedRealDataDir() / "tum-fr1desk-9frames", {"--no-poses"});
  const TrajectoryMetrics m = EvaluateTrajectory(
      ReadTrajectory(scene), ReadTrajectory(scene / "ground_truth" / "frames.csv"));
  EXPECT_EQ(m.matched, 9);
  EXPECT_LT(m.ate_rigid_rmse_m, 0.02);
  std::printf("TUM fr1/desk (9 frames) ATE %.2f cm after a rigid fit\n", 100 * m.ate_rigid_rmse_m);
}

// Without --voxel-size, a close-range 640x480 scan gets voxels of two depth pixels at its median
// depth (1.1 m): 4.3 mm, and at least 4x the triangles of the 1 cm mesh.
TEST(RealRecon, TumFr1DeskGetsFineVoxelsFromItsDepth) {
  SL_REQUIRE_SHARED_DATA("tum-fr1desk-9frames");
  TempDir dir;
  const fs::path scene = ImportAndIntegrate(
      dir, testing::SharedRealDataDir() / "tum-fr1desk-9frames", {"--no-poses"}, {});
  const nlohmann::json fusion = Report(scene)["fusion"];
  EXPECT_NEAR(fusion["voxel_size_from"]["median_depth_m"].get<double>(), 1.12, 0.05);
  EXPECT_NEAR(fusion["voxel_size_m"].get<double>(), 0.0043, 0.0003);
  const size_t fine = ReadMesh(scene / "scene" / "integrated.ply").triangles.size();
  const testing::CliResult r = RunCli({"integrate", scene.string(), "-q", "--voxel-size", "0.01"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(Report(scene)["fusion"]["voxel_size_from"], "given");
  const size_t coarse = ReadMesh(scene / "scene" / "integrated.ply").triangles.size();
  EXPECT_GE(fine, 4 * coarse) << fine << " triangles at 4.3 mm, " << coarse << " at 1 cm";
}

TEST(RealRecon, StrayDepthOnlyCaptureIntegrates) {
  SL_REQUIRE_SHARED_DATA("stray-eyeq-capture-a");
  TempDir dir;
  const fs::path scene =
      ImportAndIntegrate(dir, testing::SharedRealDataDir() / "stray-eyeq-capture-a");
  const nlohmann::json report = Report(scene);
  EXPECT_EQ(report["poses"]["mode"], "refine");
  EXPECT_EQ(report["poses"]["registration"], "icp");
  EXPECT_GT(report["poses"]["keyframes"].size(), 20u);
  EXPECT_EQ(report["frames"]["fused"], 580);
  const Mesh mesh = ReadMesh(scene / "scene" / "integrated.ply");
  EXPECT_GT(mesh.triangles.size(), 100000u);
  EXPECT_FALSE(mesh.HasColors()) << "a depth-only mesh has no vertex colours";
  EXPECT_TRUE(mesh.HasNormals());
}

}  // namespace
}  // namespace scenelabel

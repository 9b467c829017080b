// `scenelabel fit` and `scenelabel propose` on an integrated synthetic scene: a ray from a capture
// camera onto each object gives a box close to its true box, with the class asked for; propose
// finds most objects, with their classes, beside the boxes; bad input gets one line, exit 2, and
// the scene's annotations.json stays as it was.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

#include "scenelabel/io/annotations.h"
#include "scenelabel/io/json_util.h"
#include "scenelabel/io/ply_io.h"
#include "scenelabel/io/poses.h"
#include "scenelabel/io/scene_layout.h"
#include "scenelabel/segment/proposals.h"
#include "scenelabel/studio/box_tools.h"
#include "scenelabel/util/text.h"
#include "testing/testing.h"

namespace scenelabel {
namespace {
namespace fs = std::filesystem;
using testing::CliResult;
using testing::RunCli;
using testing::TempDir;

std::string RayDownOnto(const OrientedBox& box) {
  const Eigen::Vector3d o = box.center + Eigen::Vector3d(0, 2, 0);
  return FormatDouble(o.x()) + "," + FormatDouble(o.y()) + "," + FormatDouble(o.z()) + ",0,-1,0";
}

std::string RayText(const ViewRay& ray) {
  std::string out;
  for (int k = 0; k < 6; ++k)
    out += (k ? "," : "") + FormatDouble(k < 3 ? ray.origin[k] : ray.direction[k - 3]);
  return out;
}

// A ray from the first capture camera (every 5th) that sees the object's middle, or a point up
// its axis: the surface it meets first lies in the object's true box.
std::optional<ViewRay> RayFromACamera(const ScenePicker& picker, const std::vector<Rigid3d>& poses,
                                      const OrientedBox& box) {
  for (const double lift : {0.0, 0.2, 0.4})
    for (size_t i = 0; i < poses.size(); i += 5) {
      ViewRay ray;
      ray.origin = poses[i].translation;
      const Eigen::Vector3d aim =
          box.center + box.rotation * Eigen::Vector3d(0, lift * box.dimensions.y(), 0);
      ray.direction = (aim - ray.origin).normalized();
      const auto hit = picker.Pick(ray);
      if (hit && box.Contains(hit->point, 0.01)) return ray;
    }
  return std::nullopt;
}

TEST(FitE2E, ARayOntoEachObjectFitsItsTrueBoxWithTheClassAskedFor) {
  TempDir dir;
  const std::string error = testing::MakeSynthScene(dir.path(), 4, 40);
  ASSERT_TRUE(error.empty()) << error;
  const fs::path scene = dir.path() / "ds" / "cap";
  const Annotations truth = ReadAnnotations(SceneLayout(scene).GroundTruth().Boxes());
  ASSERT_FALSE(truth.boxes.empty());
  const std::string before = ReadTextFile(scene / "annotations.json");
  const SceneLayout layout(scene);
  const ScenePicker picker(ReadMesh(layout.IntegratedMesh()));
  const std::vector<Rigid3d> poses = ReadTrajectoryLog(layout.TrajectoryLog());
  double sum = 0;
  for (const BoxAnnotation& object : truth.boxes) {
    const std::optional<ViewRay> ray = RayFromACamera(picker, poses, object.box);
    ASSERT_TRUE(ray) << "class " << object.class_id;
    const CliResult r = RunCli({"fit", scene.string(), "--ray", RayText(*ray), "--class",
                                std::to_string(object.class_id)});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const nlohmann::json j = nlohmann::json::parse(r.out);
    EXPECT_EQ(j.at("class_id").get<int>(), object.class_id);
    nlohmann::json doc = {{"bounding_boxes", nlohmann::json::array({j})}};
    const Annotations fitted = ParseAnnotations(doc, "fit output");
    const double iou = BoxIou3d(fitted.boxes[0].box, object.box);
    EXPECT_GT(iou, 0.4) << "class " << object.class_id << " ray " << RayText(*ray) << ": " << r.out;
    sum += iou;
  }
  EXPECT_GT(sum / truth.boxes.size(), 0.65);
  EXPECT_EQ(ReadTextFile(scene / "annotations.json"), before);  // fit only prints
}

// Without --class the fit takes the class whose metadata size fits the object best, as the
// studio's automatic class does.
TEST(FitE2E, WithoutAClassTheSizeThatFitsGivesTheClass) {
  TempDir dir;
  const std::string error = testing::MakeSynthScene(dir.path(), 4, 40);
  ASSERT_TRUE(error.empty()) << error;
  const fs::path scene = dir.path() / "ds" / "cap";
  const Annotations truth = ReadAnnotations(SceneLayout(scene).GroundTruth().Boxes());
  const SceneLayout layout(scene);
  const ScenePicker picker(ReadMesh(layout.IntegratedMesh()));
  const std::vector<Rigid3d> poses = ReadTrajectoryLog(layout.TrajectoryLog());
  const DatasetMetadata metadata = ReadMetadata(layout.FindMetadata());
  ASSERT_GE(metadata.classes.size(), 2u);
  int right = 0;
  for (const BoxAnnotation& object : truth.boxes) {
    const std::optional<ViewRay> ray = RayFromACamera(picker, poses, object.box);
    ASSERT_TRUE(ray);
    const CliResult r = RunCli({"fit", scene.string(), "--ray", RayText(*ray)});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const int class_id = nlohmann::json::parse(r.out).at("class_id").get<int>();
    EXPECT_NE(metadata.Find(class_id), nullptr) << class_id;
    right += class_id == object.class_id;
  }
  std::printf("%d of %zu classes right\n", right, truth.boxes.size());
  EXPECT_GE(right + 1, static_cast<int>(truth.boxes.size()));  // 5 of 5 when written
}

TEST(FitE2E, BadInputGivesOneLineAndExit2) {
  TempDir dir;
  const std::string error = testing::MakeSynthScene(dir.path(), 4, 40);
  ASSERT_TRUE(error.empty()) << error;
  const fs::path scene = dir.path() / "ds" / "cap";
  const std::string before = ReadTextFile(scene / "annotations.json");
  const OrientedBox object = ReadAnnotations(SceneLayout(scene).GroundTruth().Boxes()).boxes[0].box;
  struct Case {
    std::vector<std::string> args;
    std::string names;
  };
  const std::vector<Case> cases = {
      {{"fit", scene.string(), "--ray", "0,50,0,0,1,0"}, "misses"},         // away from the scene
      {{"fit", scene.string(), "--ray", "0,0,0,0,0,0"}, "--ray"},           // no direction
      {{"fit", scene.string(), "--ray", "1,2,3"}, "six numbers"},           // too few numbers
      {{"fit", scene.string(), "--ray", "1,2,nan,0,-1,0"}, "six numbers"},  // not finite
      {{"fit", scene.string(), "--ray", RayDownOnto(object), "--class", "99"}, "metadata.json"},
      {{"fit", (dir.path() / "ds").string(), "--ray", RayDownOnto(object)}, "integrated.ply"},
  };
  for (const Case& c : cases) {
    const CliResult r = RunCli(c.args);
    EXPECT_EQ(r.exit_code, 2) << c.args[3] << ": " << r.err;
    EXPECT_NE(r.err.find(c.names), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_TRUE(r.out.empty()) << r.out;
  }
  // A ray straight down onto the floor far from every object meets only support.
  const Eigen::Vector3d far = object.center + Eigen::Vector3d(3, 0, 3);
  const CliResult floor =
      RunCli({"fit", scene.string(), "--ray",
              FormatDouble(far.x()) + ",5," + FormatDouble(far.z()) + ",0,-1,0"});
  EXPECT_EQ(floor.exit_code, 2) << floor.out;
  EXPECT_EQ(ReadTextFile(scene / "annotations.json"), before);
}

TEST(ProposeE2E, ProposalsFindTheObjectsBesideTheBoxesAndBadInputChangesNothing) {
  TempDir dir;
  const std::string error = testing::MakeSynthScene(dir.path(), 4, 40);
  ASSERT_TRUE(error.empty()) << error;
  const fs::path scene = dir.path() / "ds" / "cap";
  const Annotations before = ReadAnnotations(scene / "annotations.json");
  const CliResult r = RunCli({"propose", scene.string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Annotations after = ReadAnnotations(scene / "annotations.json");
  auto without_proposals = [](Annotations a) {
    a.proposals.clear();
    return AnnotationsToJson(a);
  };
  EXPECT_EQ(without_proposals(after), without_proposals(before));  // what label reads
  ASSERT_FALSE(after.proposals.empty());
  EXPECT_TRUE(fs::exists(scene / "annotations.json.bak"));
  const Annotations truth = ReadAnnotations(SceneLayout(scene).GroundTruth().Boxes());
  int found = 0, right_class = 0;
  for (const BoxAnnotation& object : truth.boxes) {
    for (const ProposalAnnotation& p : after.proposals) {
      if (UprightBoxIou(p.box.box, object.box, Eigen::Vector3d::UnitY()) < 0.5) continue;
      ++found;
      right_class += p.box.class_id == object.class_id;
      break;
    }
  }
  EXPECT_GE(found * 2, static_cast<int>(truth.boxes.size()));  // at least half the objects
  EXPECT_GE(right_class * 4, found * 3);
  for (const ProposalAnnotation& p : after.proposals) EXPECT_TRUE(p.score >= 0 && p.score <= 1);
  // Bad input: one line, exit 2, annotations.json as it was.
  const std::string kept = ReadTextFile(scene / "annotations.json");
  for (const auto& [args, names] : std::vector<std::pair<std::vector<std::string>, std::string>>{
           {{"propose", scene.string(), "--min-score", "2"}, "--min-score"},
           {{"propose", (dir.path() / "ds").string()}, "integrated.ply"}}) {
    const CliResult bad = RunCli(args);
    EXPECT_EQ(bad.exit_code, 2) << bad.err;
    EXPECT_NE(bad.err.find(names), std::string::npos) << bad.err;
    EXPECT_EQ(std::count(bad.err.begin(), bad.err.end(), '\n'), 1) << bad.err;
  }
  EXPECT_EQ(ReadTextFile(scene / "annotations.json"), kept);
}

// A close-range scan without gravity (TUM fr1/desk, 9 frames, tracked from scratch, voxels from
// its depth: 4.3 mm): up from the desk within 5 degrees of the desk's normal, and a fit on the
// mouse within 30 % of its size on every side. Both were measured on frame 0's depth (the scene's
// world is that camera): the desk's normal by a plane fit (RANSAC, 5 mm inliers, then least
// squares) over the lower half of the image, the mouse as the pixels 8-10 mm or more above the
// desk, connected to the clicked one, 12.2 x 5.15 x 3.7 cm.
TEST(FitE2E, TumDeskUpFromTheDeskAndAFitOnTheMouse) {
  SL_REQUIRE_SHARED_DATA("tum-fr1desk-9frames");
  TempDir dir;
  const fs::path capture = testing::SharedRealDataDir() / "tum-fr1desk-9frames";
  CliResult r =
      RunCli({"import", capture.string(), "--out", (dir / "ds").string(), "--no-poses", "-q"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const fs::path scene = dir / "ds" / capture.filename();
  r = RunCli({"integrate", scene.string(), "-q"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // Through the mouse's pixel (87, 285) from camera 0 (fx 517.3, fy 516.5, cx 318.6, cy 255.3).
  r = RunCli({"fit", scene.string(), "--ray", "0,0,0,-0.44757,0.05750,1"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::vector<double> u = RequireNumbers(ReadJsonFile(SceneLayout(scene).Up()).at("up"), 3,
                                               "up", SceneLayout(scene).Up());
  const Eigen::Vector3d up = Eigen::Vector3d(u[0], u[1], u[2]).normalized();
  const Eigen::Vector3d desk = Eigen::Vector3d(-0.0278, -0.6893, -0.7239).normalized();
  EXPECT_LT(std::acos(std::min(1.0, up.dot(desk))) * 180 / M_PI, 5.0);
  nlohmann::json doc = {{"bounding_boxes", nlohmann::json::array({nlohmann::json::parse(r.out)})}};
  const OrientedBox box = ParseAnnotations(doc, "fit output").boxes[0].box;
  double height = 0;
  std::vector<double> across;
  for (int a = 0; a < 3; ++a) {
    const double along_up = std::abs((box.rotation * Eigen::Vector3d::Unit(a)).dot(up));
    if (along_up > 0.99) height = box.dimensions[a];
    if (along_up < 0.01) across.push_back(box.dimensions[a]);
  }
  ASSERT_EQ(across.size(), 2u) << "the box stands upright along up: " << r.out;
  std::sort(across.begin(), across.end());
  EXPECT_NEAR(across[1], 0.122, 0.3 * 0.122) << r.out;
  EXPECT_NEAR(across[0], 0.0515, 0.3 * 0.0515) << r.out;
  EXPECT_NEAR(height, 0.037, 0.3 * 0.037) << r.out;
  std::printf("TUM fr1/desk: up %.1f deg from the desk; mouse %.1f x %.1f x %.1f cm\n",
              std::acos(std::min(1.0, up.dot(desk))) * 180 / M_PI, 100 * across[1], 100 * across[0],
              100 * height);
}

}  // namespace
}  // namespace scenelabel

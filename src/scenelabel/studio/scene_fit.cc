#include "scenelabel/studio/scene_fit.h"

#include <string>

#include "scenelabel/io/json_util.h"
#include "scenelabel/io/ply_io.h"
#include "scenelabel/io/poses.h"
#include "scenelabel/segment/proposals.h"
#include "scenelabel/segment/scene_up.h"
#include "scenelabel/studio/box_tools.h"
#include "scenelabel/util/error.h"

namespace scenelabel {
namespace fs = std::filesystem;

namespace {

// The first camera's up in the world: -y of its OpenCV axes.
Eigen::Vector3d FirstCameraUp(const SceneLayout& layout) {
  if (fs::exists(layout.TrajectoryLog())) {
    const std::vector<Rigid3d> poses = ReadTrajectoryLog(layout.TrajectoryLog());
    if (!poses.empty()) return (poses[0].rotation * Eigen::Vector3d(0, -1, 0)).normalized();
  }
  return Eigen::Vector3d(0, -1, 0);
}

std::optional<Eigen::Vector3d> StoredUp(const SceneLayout& layout) {
  if (!fs::exists(layout.Up())) return std::nullopt;
  const nlohmann::json j = ReadJsonFile(layout.Up());
  const std::vector<double> v =
      RequireNumbers(RequireField(j, "up", layout.Up()), 3, "up", layout.Up());
  const Eigen::Vector3d up(v[0], v[1], v[2]);
  if (!(up.norm() > 1e-6))
    throw InputError(layout.Up().string(), "up", "expected a non-zero direction");
  return up.normalized();
}

}  // namespace

Eigen::Vector3d SceneUp(const SceneLayout& layout, bool* gravity_aligned) {
  const fs::path capture = layout.CaptureInfo();
  const bool aligned = fs::exists(capture) && ReadCaptureInfo(capture).gravity_aligned;
  if (gravity_aligned) *gravity_aligned = aligned;
  if (aligned) return Eigen::Vector3d(0, 1, 0);
  if (const auto stored = StoredUp(layout)) return *stored;
  return FirstCameraUp(layout);
}

Eigen::Vector3d EstimateSceneUp(const SceneLayout& layout, const SurfaceGraph& graph,
                                const SceneSegments& segments) {
  bool aligned = false;
  Eigen::Vector3d known = SceneUp(layout, &aligned);
  if (aligned || fs::exists(layout.Up())) return known;
  const std::optional<UpEstimate> e = EstimateUp(graph, segments, known);
  if (!e) return known;
  WriteJsonFile(layout.Up(),
                {{"up", {e->up.x(), e->up.y(), e->up.z()}},
                 {"source", "support plane"},
                 {"plane_area_m2", e->plane_area_m2},
                 {"planes", e->planes},
                 {"angle_to_first_camera_up_deg", e->angle_to_hint_deg}},
                /*keep_backup=*/false);
  return e->up;
}

void StoreUserUp(const SceneLayout& layout, const Eigen::Vector3d& up,
                 const Eigen::Vector3d& point) {
  bool aligned = false;
  SceneUp(layout, &aligned);
  if (aligned)
    throw InputError(layout.CaptureInfo().string(), "gravity_aligned",
                     "this capture has gravity: its up stays +y");
  const Eigen::Vector3d u = up.normalized();
  WriteJsonFile(layout.Up(),
                {{"up", {u.x(), u.y(), u.z()}},
                 {"source", "user"},
                 {"horizontal_surface_at", {point.x(), point.y(), point.z()}}},
                /*keep_backup=*/true);
}

namespace {

void RequireMesh(const SceneLayout& layout) {
  if (!fs::exists(layout.IntegratedMesh()))
    throw InputError(layout.IntegratedMesh().string(), "",
                     "expected an integrated scene: run `scenelabel integrate` first");
}

DatasetMetadata SceneMetadata(const SceneLayout& layout) {
  const fs::path path = layout.FindMetadata();
  return !path.empty() && fs::exists(path) ? ReadMetadata(path) : DatasetMetadata();
}

Mesh SceneMesh(const SceneLayout& layout) {
  Mesh mesh = ReadMesh(layout.IntegratedMesh());
  if (!mesh.HasNormals()) mesh.ComputeVertexNormals();
  return mesh;
}

}  // namespace

BoxAnnotation FitInScene(const fs::path& scene, const ViewRay& ray, std::optional<int> class_id) {
  const SceneLayout layout(scene);
  RequireMesh(layout);
  if (!ray.direction.allFinite() || !ray.origin.allFinite() || ray.direction.norm() < 1e-9)
    throw InputError("--ray", "", "expected a finite origin and a non-zero direction");
  const DatasetMetadata metadata = SceneMetadata(layout);
  const ClassInfo* info = class_id ? metadata.Find(*class_id) : nullptr;
  if (class_id && !info && !metadata.classes.empty())
    throw InputError(layout.FindMetadata().string(), "",
                     "expected class " + std::to_string(*class_id) + " to be listed");
  const ScenePicker picker(SceneMesh(layout));
  ViewRay unit = ray;
  unit.direction.normalize();
  const std::optional<SurfaceHit> hit = picker.Pick(unit);
  if (!hit)
    throw InputError("--ray", "", "expected a ray that meets the scene's surface; it misses");
  const Eigen::Vector3d up = EstimateSceneUp(layout, picker.Graph(), picker.Segments());
  BoxAnnotation box;
  box.class_id = class_id.value_or(metadata.classes.empty() ? 0 : metadata.classes[0].class_id);
  std::optional<SegmentFit> fit;
  if (!class_id && metadata.classes.size() >= 2) {
    // No class given: the class whose size fits, as the studio's automatic class does.
    fit = FitObjectAnyClassAtHit(picker, *hit, up, metadata.classes, &box.class_id);
  } else {
    fit = FitObjectAtHit(picker, *hit, up, info ? &info->size : nullptr);
  }
  if (!fit)
    throw InputError("--ray", "",
                     "expected a ray that meets an object; it meets a supporting surface");
  box.box = fit->box;
  return box;
}

SceneProposals ProposeForScene(const fs::path& scene, const ProposalOptions& options) {
  const SceneLayout layout(scene);
  RequireMesh(layout);
  options.Validate();
  const DatasetMetadata metadata = SceneMetadata(layout);
  const Mesh mesh = SceneMesh(layout);
  const SurfaceGraph graph = BuildSurfaceGraph(mesh);
  const SceneSegments segments = SegmentScene(graph);
  std::vector<Eigen::Vector3d> sizes;
  for (const ClassInfo& c : metadata.classes) sizes.push_back(c.size);
  SceneProposals out;
  out.up = EstimateSceneUp(layout, graph, segments);
  for (const Proposal& p : ProposeObjects(graph, segments, out.up, sizes, options)) {
    ProposalAnnotation a;
    a.box.class_id = p.class_index >= 0 ? metadata.classes[p.class_index].class_id : 0;
    a.box.box = p.box;
    a.score = p.score;
    out.proposals.push_back(std::move(a));
  }
  return out;
}

ProposeResult ProposeInScene(const fs::path& scene, double min_score) {
  const SceneLayout layout(scene);
  RequireMesh(layout);
  ProposalOptions options;
  options.min_score = min_score;
  options.Validate();
  Annotations annotations;
  if (fs::exists(layout.Annotations())) annotations = ReadAnnotations(layout.Annotations());
  annotations.proposals = ProposeForScene(scene, options).proposals;
  WriteAnnotations(layout.Annotations(), annotations);
  return {annotations.proposals.size(), layout.Annotations()};
}

}  // namespace scenelabel

#include "scenelabel/studio/scene_fit.h"

#include <string>

#include "scenelabel/io/ply_io.h"
#include "scenelabel/studio/box_tools.h"
#include "scenelabel/util/error.h"

namespace scenelabel {
namespace fs = std::filesystem;

Eigen::Vector3d SceneUp(const SceneLayout& layout, bool* gravity_aligned) {
  const fs::path capture = layout.CaptureInfo();
  const bool aligned = fs::exists(capture) && ReadCaptureInfo(capture).gravity_aligned;
  if (gravity_aligned) *gravity_aligned = aligned;
  return aligned ? Eigen::Vector3d(0, 1, 0) : Eigen::Vector3d(0, -1, 0);
}

BoxAnnotation FitInScene(const fs::path& scene, const ViewRay& ray, std::optional<int> class_id) {
  const SceneLayout layout(scene);
  if (!fs::exists(layout.IntegratedMesh()))
    throw InputError(layout.IntegratedMesh().string(), "",
                     "expected an integrated scene: run `scenelabel integrate` first");
  if (!ray.direction.allFinite() || !ray.origin.allFinite() || ray.direction.norm() < 1e-9)
    throw InputError("--ray", "", "expected a finite origin and a non-zero direction");
  const fs::path metadata_path = layout.FindMetadata();
  DatasetMetadata metadata;
  if (!metadata_path.empty() && fs::exists(metadata_path)) metadata = ReadMetadata(metadata_path);
  const ClassInfo* info = class_id ? metadata.Find(*class_id) : nullptr;
  if (class_id && !info && !metadata.classes.empty())
    throw InputError(metadata_path.string(), "",
                     "expected class " + std::to_string(*class_id) + " to be listed");
  Mesh mesh = ReadMesh(layout.IntegratedMesh());
  if (!mesh.HasNormals()) mesh.ComputeVertexNormals();
  const ScenePicker picker(std::move(mesh));
  ViewRay unit = ray;
  unit.direction.normalize();
  const std::optional<SurfaceHit> hit = picker.Pick(unit);
  if (!hit)
    throw InputError("--ray", "", "expected a ray that meets the scene's surface; it misses");
  const std::optional<SegmentFit> fit =
      FitObjectAtHit(picker, *hit, SceneUp(layout), info ? &info->size : nullptr);
  if (!fit)
    throw InputError("--ray", "",
                     "expected a ray that meets an object; it meets a supporting surface");
  BoxAnnotation box;
  box.class_id = class_id.value_or(0);
  box.box = fit->box;
  return box;
}

}  // namespace scenelabel

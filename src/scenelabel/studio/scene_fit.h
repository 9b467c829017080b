// `scenelabel fit`: the studio's Shift+click fit on a scene folder, for scripts, tests and batch
// use. The same steps as the window: the scene's up, the mesh under the ray (ScenePicker), the
// segment's box (FitObjectAtHit) with the class's metadata size as a prior.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <optional>

#include "scenelabel/io/annotations.h"
#include "scenelabel/io/scene_layout.h"
#include "scenelabel/studio/view_camera.h"

namespace scenelabel {

// The scene's up: +y for gravity-aligned phone captures (capture.json), else -y (the first
// camera's OpenCV axes). `gravity_aligned` (may be null) tells which.
Eigen::Vector3d SceneUp(const SceneLayout& layout, bool* gravity_aligned = nullptr);

// The fitted box under `ray` in an integrated scene, with `class_id` (its metadata size, when
// metadata.json has the class, is the prior). Throws InputError: no integrated mesh, a class the
// metadata does not list (when the scene has metadata), a ray that meets no surface or only a
// support surface.
BoxAnnotation FitInScene(const std::filesystem::path& scene, const ViewRay& ray,
                         std::optional<int> class_id);

}  // namespace scenelabel

// `scenelabel fit` and `scenelabel propose` on a scene folder. fit is the studio's Shift+click,
// for scripts, tests and batch use: the same steps as the window (the scene's up, the mesh under
// the ray through ScenePicker, the segment's box through FitObjectAtHit with the class's metadata
// size as a prior). propose writes a box for every object candidate (ProposeObjects) into the
// `proposals` list of annotations.json.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <optional>
#include <vector>

#include "scenelabel/io/annotations.h"
#include "scenelabel/io/scene_layout.h"
#include "scenelabel/segment/proposals.h"
#include "scenelabel/segment/scene_segments.h"
#include "scenelabel/studio/view_camera.h"

namespace scenelabel {

// The scene's up as far as known without the mesh: +y for gravity-aligned phone captures
// (capture.json); else the estimate in scene/up.json when there is one; else the first camera's
// up (-y of its OpenCV axes, through trajectory.log). `gravity_aligned` (may be null) tells
// whether it came from gravity.
Eigen::Vector3d SceneUp(const SceneLayout& layout, bool* gravity_aligned = nullptr);

// SceneUp, estimating it from the mesh's support planes (EstimateUp) and storing it in
// scene/up.json (atomic) when the capture has no gravity and there is no estimate yet.
Eigen::Vector3d EstimateSceneUp(const SceneLayout& layout, const SurfaceGraph& graph,
                                const SceneSegments& segments);

// "This surface is horizontal": stores `up` (unit) as the scene's up in scene/up.json (atomic), as
// set by the user at `point`; fit, propose and the studio use it from then on. Throws InputError
// for a capture with gravity (phone captures keep +y).
void StoreUserUp(const SceneLayout& layout, const Eigen::Vector3d& up,
                 const Eigen::Vector3d& point);

// The fitted box under `ray` in an integrated scene, with `class_id` (its metadata size, when
// metadata.json has the class, is the prior); without one, and two or more classes in
// metadata.json, with the class whose size fits best (FitObjectAnyClassAtHit). Throws InputError:
// no integrated mesh, a class the metadata does not list (when the scene has metadata), a ray that
// meets no surface or only a support surface.
BoxAnnotation FitInScene(const std::filesystem::path& scene, const ViewRay& ray,
                         std::optional<int> class_id);

// The scene's object proposals, as `propose` writes them, without touching annotations.json:
// each with the class of metadata.json whose size fits best (class 0 without metadata), boxes
// upright along `up` (SceneUp; estimated and stored where the capture has no gravity). Throws
// InputError: no integrated mesh, an unreadable metadata.json.
struct SceneProposals {
  Eigen::Vector3d up = Eigen::Vector3d::UnitY();
  std::vector<ProposalAnnotation> proposals;
};
SceneProposals ProposeForScene(const std::filesystem::path& scene, const ProposalOptions& options);

struct ProposeResult {
  size_t proposals = 0;
  std::filesystem::path annotations;
};

// Replaces the `proposals` of the scene's annotations.json (made when absent; boxes, keypoints,
// rectangles and unknown fields kept; atomic, the previous file kept as .bak) with
// ProposeForScene's proposals scoring at least `min_score`. Throws InputError as ProposeForScene
// does, and for an unreadable annotations.json.
ProposeResult ProposeInScene(const std::filesystem::path& scene, double min_score);

}  // namespace scenelabel

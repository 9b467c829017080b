// The geometry each box labels, better than "every triangle in the box" (the paper's rule):
//
// 1. Support removal. A loose box around an object on a floor (or against a wall) also holds a
//    piece of that floor. Planes found in a shell around the box (scene geometry just outside
//    it, which is background by definition of a box that holds its object) are followed into
//    the box; triangles lying on one of them there belong to the background, not the object.
// 2. Fine re-fusion. The scene mesh is fused at 1 cm, which rounds silhouettes by about half a
//    voxel: several pixels on a thin leg at 1920x1440. Each box's region is fused again from all
//    frames' depth at a finer voxel (3 mm by default) and its triangles replace the coarse ones.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "scenelabel/geometry/mesh.h"
#include "scenelabel/geometry/plane.h"
#include "scenelabel/geometry/rigid3d.h"
#include "scenelabel/io/annotations.h"
#include "scenelabel/labels/frame_labeler.h"
#include "scenelabel/recon/scene_frames.h"
#include "scenelabel/segment/ownership.h"
#include "scenelabel/segment/scene_segments.h"
#include "scenelabel/segment/support_surfaces.h"
#include "scenelabel/segment/surface_graph.h"

namespace scenelabel {

class SceneFrames;

struct SupportOptions {
  double shell_m = 0.06;             // width of the shell searched for support planes
  double inlier_m = 0.012;           // plane distance of a support point
  double max_normal_deg = 35.0;      // normal agreement of a support point
  double min_shell_fraction = 0.15;  // a plane must hold this much of the shell
  int max_planes = 3;

  void Validate() const;  // throws OptionError naming the field
};

// Ownership from the geometry (segment/ownership.h): the scene's support surfaces (when
// `support` is given) and whatever lies beyond every box's reach are background; the rest goes
// to the box whose surface reaches it cheapest. The default of `label`.
// `support_triangles`, when given, is set to the number of support triangles within a box's
// reach (what support removal took from the boxes).
LabelMesh SurfaceLabelMesh(const Mesh& scene, const Annotations& annotations,
                           const SupportSurfaceOptions* support, const OwnershipOptions& reach,
                           size_t* support_triangles = nullptr);
// The same with the scene's triangle graph (BuildSurfaceGraph(scene)) and, when not null, its
// segmentation (SegmentScene(graph), for reach.segment_*; segmented here when null) built once by
// the caller: the studio's preview reruns ownership on every edit of the boxes.
LabelMesh SurfaceLabelMesh(const Mesh& scene, const SurfaceGraph& graph,
                           const SceneSegments* segments, const Annotations& annotations,
                           const SupportSurfaceOptions* support, const OwnershipOptions& reach,
                           size_t* support_triangles = nullptr);

// Planes that carry at least min_shell_fraction of the scene vertices in the shell around `box`
// (RANSAC, deterministic). `scene` must have normals.
std::vector<Plane> FindSupportPlanes(const Mesh& scene, const OrientedBox& box,
                                     const SupportOptions& options = {});

// Sets owner -1 on triangles owned by a box whose three vertices lie on one of its support planes.
// Returns the number of triangles released.
size_t RemoveSupport(LabelMesh* mesh, const Annotations& annotations,
                     const SupportOptions& options = {});

struct RefineOptions {
  double voxel_size = 0.003;  // metres (3 mm scored best on synth: 2, 3, 4 mm measured)
  // A box whose owned surface (surface ownership) is larger than max_cells voxel faces of
  // voxel_size is fused coarser, at sqrt(area / max_cells): a box around a whole table and what
  // stands on it needs neither 3 mm nor the gigabytes and minutes that would cost. 4e5 faces of
  // 3 mm are 3.6 m², more than the largest object of the benchmark shows (a barrier, about 2.8 m²).
  double max_cells = 4e5;
  double truncation_voxels = 4.0;
  double behind_voxels = 0.0;  // TsdfOptions::behind_voxels (0: the truncation)
  // The same for a box thinner than twice the truncation distance (a pole, a stem), whose views
  // from one side would otherwise widen it on the other; 0: behind_voxels.
  double thin_behind_voxels = 3.0;
  double margin_m = 0.03;  // the region fused is the box (or what it owns) grown by this
  // A fine triangle takes the owner of the nearest coarse triangle within this distance.
  double owner_radius_m = 0.02;
  // Where the coarse mesh has nothing within owner_radius_m (a thin part it missed), a fine
  // triangle is the box's when it lies within this distance of the box and joins its owned fine
  // surface.
  double unowned_margin_m = 0.01;
  float min_weight = 3.0f;
  // The fine mesh is decimated where that moves it by at most this (metres; 0 = keep it all).
  double simplify_error_m = 0.0003;
  double max_depth = 3.0;
  int confidence_threshold = 2;
  EdgeFilter edge_filter = EdgeFilter::kAuto;  // scene_frames.h

  void Validate() const;  // throws OptionError naming the field
};

struct RefineStats {
  int boxes_refined = 0;
  size_t coarse_triangles_replaced = 0;
  size_t fine_triangles = 0;
  std::vector<double> voxel_sizes;  // per box, metres (0: not refined)
  double seconds = 0.0;
};

// Re-fuses each box's region from the scene's depth frames (poses world_from_camera, one per
// frame; frames with use[i] false are skipped) and replaces the triangles that box owns with the
// finer ones.
//
// With `surface_owners` (the mesh came from SurfaceLabelMesh), the region is what the box owns,
// grown by the margin, and a fine triangle is the box's when the nearest coarse surface with a
// similar normal is (so no neighbour's surface and no support is fused again: every surface is
// drawn once), or, where the coarse mesh has none (a thin part it missed), when it lies inside
// the box. Without, the region is the box grown by the margin and a fine triangle is the box's
// when it meets the box and is not on its support planes (when `support` is given).
RefineStats RefineObjects(const SceneFrames& frames, const std::vector<Rigid3d>& poses,
                          const std::vector<char>& use, const Annotations& annotations,
                          const RefineOptions& options, const SupportOptions* support,
                          bool surface_owners, LabelMesh* mesh);

}  // namespace scenelabel

// The studio's geometric tools, without OpenGL: picking the scene mesh under a ray (Embree), a
// box placed standing on the clicked surface, one-click fitting of a tight box to the object
// under the click, and 3D IoU of two boxes (for the fitting benchmark).
#pragma once

#include <Eigen/Core>
#include <memory>
#include <optional>
#include <vector>

#include "scenelabel/geometry/mesh.h"
#include "scenelabel/geometry/oriented_box.h"
#include "scenelabel/io/annotations.h"
#include "scenelabel/segment/segment_fit.h"
#include "scenelabel/studio/view_camera.h"

namespace scenelabel {

struct SurfaceHit {
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal = Eigen::Vector3d::UnitY();  // facing the ray's origin
  int triangle = -1;
  double distance = 0.0;
};

class ScenePicker {
 public:
  explicit ScenePicker(Mesh mesh);
  ~ScenePicker();
  ScenePicker(const ScenePicker&) = delete;
  ScenePicker& operator=(const ScenePicker&) = delete;

  std::optional<SurfaceHit> Pick(const ViewRay& ray) const;
  const Mesh& mesh() const { return mesh_; }
  // Triangles sharing a vertex with triangle t.
  void Neighbours(int t, std::vector<int>* out) const;
  // The mesh's surface graph and scene segmentation (scene_segments.h), built on the first call
  // (thread-safe), then kept.
  const SceneSegments& Segments() const;
  const SurfaceGraph& Graph() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  Mesh mesh_;
  std::vector<int> vertex_offsets_, vertex_triangles_;  // vertex -> triangles (CSR)
};

// A box of `size` (box-frame extents) standing on the hit surface: its bottom face touches the
// hit point. Up is `up` when the scene is gravity-aligned, else the surface normal; the box faces
// the viewer (its +z axis turned towards -view_direction).
OrientedBox PlaceBoxOnSurface(const SurfaceHit& hit, const Eigen::Vector3d& up,
                              bool gravity_aligned, const Eigen::Vector3d& size,
                              const Eigen::Vector3d& view_direction);

struct FitOptions {
  double radius_m = 0.7;  // horizontal reach of the region growing from the hit
  double support_tolerance_m = 0.015;
  double support_normal_deg = 30.0;
  double max_edge_m = 0.045;            // larger gaps between surface points are not crossed
  double footprint_clearance_m = 0.03;  // the footprint ignores points this close to the support

  void Validate() const;  // throws OptionError naming the field
};

struct FitResult {
  OrientedBox box;
  size_t vertices = 0;          // in the segmented object
  bool found_support = false;   // a supporting plane was found below the hit
  double support_height = 0.0;  // along up
};

// Segments the object under the hit: region growing over the mesh from the hit triangle, not
// crossing the supporting plane (the nearest well-populated up-facing level below the hit) nor
// depth gaps, within radius_m; then a gravity-aligned tight box: the minimum-area rectangle of the
// region in the horizontal plane and its height range from the support up. Empty when the hit
// is on the support itself.
std::optional<FitResult> FitBoxAtHit(const ScenePicker& picker, const SurfaceHit& hit,
                                     const Eigen::Vector3d& up, const FitOptions& options = {});

// Shift+click and `scenelabel fit`: the tight upright box of the scene segment under the hit
// (FitSegment), with the class's size as a soft prior when given. Empty on support.
std::optional<SegmentFit> FitObjectAtHit(const ScenePicker& picker, const SurfaceHit& hit,
                                         const Eigen::Vector3d& up,
                                         const Eigen::Vector3d* class_size);

// The same with the class left to the fit (FitSegmentAnyClass over the classes' sizes): *class_id
// becomes the class whose size fits best (unchanged when no class has a size).
std::optional<SegmentFit> FitObjectAnyClassAtHit(const ScenePicker& picker, const SurfaceHit& hit,
                                                 const Eigen::Vector3d& up,
                                                 const std::vector<ClassInfo>& classes,
                                                 int* class_id);

// Intersection over union of two boxes' volumes (an 80^3 grid estimate, within about 0.02).
double BoxIou3d(const OrientedBox& a, const OrientedBox& b);

// The ray's entry distance into the box, if it meets it.
std::optional<double> RayBoxDistance(const ViewRay& ray, const OrientedBox& box);

}  // namespace scenelabel

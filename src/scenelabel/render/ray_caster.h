// Ray casting and nearest-surface queries against triangle meshes with Embree 3 (Embree types stay
// in ray_caster.cc). Open3D's RaycastingScene::CastRays returns no hits on Debian 12 and its
// ComputeDistance trips an Eigen alignment assertion, so we call Embree directly.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <memory>
#include <vector>

#include "scenelabel/geometry/mesh.h"
#include "scenelabel/geometry/pinhole_camera.h"
#include "scenelabel/geometry/rigid3d.h"

namespace scenelabel {

struct RayHit {
  float t = std::numeric_limits<float>::infinity();  // distance along the (unit) direction
  int mesh = -1;                                     // index returned by AddMesh; -1 = miss
  int triangle = -1;
  float u = 0, v = 0;  // barycentrics of vertices 1 and 2
  bool Valid() const { return mesh >= 0; }
};

// Per-pixel result of rendering a pinhole view: the nearest surface at each pixel centre.
struct HitImage {
  int width = 0, height = 0;
  std::vector<float> depth;   // z in the camera frame, metres; 0 where nothing was hit
  std::vector<int32_t> mesh;  // -1 where nothing was hit
  std::vector<int32_t> triangle;
  std::vector<float> u, v;
  size_t Index(int row, int col) const { return static_cast<size_t>(row) * width + col; }
};

class RayCaster {
 public:
  RayCaster();
  ~RayCaster();
  RayCaster(const RayCaster&) = delete;
  RayCaster& operator=(const RayCaster&) = delete;

  // Adds a mesh (copied) in world coordinates and returns its index (0, 1, ...). Call Commit()
  // after the last one and before any query.
  int AddMesh(const Mesh& mesh);
  void Commit();

  // Nearest hit along origin + t * direction for t in [t_near, t_far]; direction need not be unit
  // (t is then in units of its length). Thread-safe after Commit().
  RayHit Intersect(const Eigen::Vector3f& origin, const Eigen::Vector3f& direction,
                   float t_near = 0.0f, float t_far = std::numeric_limits<float>::infinity()) const;

  // Distance from `point` to the nearest surface of any mesh, or +infinity when none lies within
  // `max_distance`. Thread-safe after Commit().
  float Distance(const Eigen::Vector3f& point,
                 float max_distance = std::numeric_limits<float>::infinity()) const;

  // One ray per pixel centre (pixel convention of pinhole_camera.h), in parallel over rows.
  void Render(const PinholeCamera& camera, const Rigid3d& world_from_camera, HitImage* out) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace scenelabel

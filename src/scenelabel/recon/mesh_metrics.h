// Mesh accuracy and completeness against a reference surface (the synthetic scene's true mesh).
#pragma once

#include <vector>

#include "scenelabel/geometry/mesh.h"
#include "scenelabel/geometry/pinhole_camera.h"
#include "scenelabel/geometry/rigid3d.h"

namespace scenelabel {

struct MeshMetrics {
  double accuracy_mean_m = 0;  // mean distance from the mesh's vertices to the reference
  double accuracy_median_m = 0;
  double accuracy_p90_m = 0;
  double completeness = 0;  // fraction of the observed reference surface within threshold
  double threshold_m = 0;
  double observed_area_m2 = 0;  // reference area seen by the cameras
  size_t samples = 0;
};

// `cameras` (with their world_from_camera poses) decide which reference triangles were observed;
// with none, the whole reference counts.
MeshMetrics EvaluateMesh(const Mesh& mesh, const Mesh& reference, double threshold_m,
                         const PinholeCamera& camera, const std::vector<Rigid3d>& poses,
                         double max_depth_m = 3.0);

}  // namespace scenelabel

#include "scenelabel/segment/scene_up.h"

#include <algorithm>
#include <cmath>

namespace scenelabel {

std::optional<UpEstimate> EstimateUp(const SurfaceGraph& graph, const SceneSegments& segments,
                                     const Eigen::Vector3d& hint, double max_angle_deg) {
  std::vector<double> area(segments.planes.size(), 0.0);
  for (int t = 0; t < graph.size(); ++t)
    if (segments.support[t] >= 0) area[segments.support[t]] += graph.area[t];
  const Eigen::Vector3d h = hint.normalized();
  const double cos_max = std::cos(max_angle_deg * M_PI / 180.0);
  std::optional<UpEstimate> best;
  for (size_t i = 0; i < segments.planes.size(); ++i) {
    Eigen::Vector3d n = segments.planes[i].normal.normalized();
    if (n.dot(h) < 0) n = -n;
    if (n.dot(h) < cos_max) continue;
    if (best && area[i] <= best->plane_area_m2) continue;
    UpEstimate e;
    e.up = n;
    e.plane_area_m2 = area[i];
    e.angle_to_hint_deg = std::acos(std::clamp(n.dot(h), -1.0, 1.0)) * 180.0 / M_PI;
    best = e;
  }
  return best;
}

}  // namespace scenelabel

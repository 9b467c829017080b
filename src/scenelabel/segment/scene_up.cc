#include "scenelabel/segment/scene_up.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace scenelabel {

std::optional<UpEstimate> EstimateUp(const SurfaceGraph& graph, const SceneSegments& segments,
                                     const Eigen::Vector3d& hint, double max_angle_deg) {
  std::vector<double> area(segments.planes.size(), 0.0);
  for (int t = 0; t < graph.size(); ++t)
    if (segments.support[t] >= 0) area[segments.support[t]] += graph.area[t];
  const Eigen::Vector3d h = hint.normalized();
  const double cos_max = std::cos(max_angle_deg * M_PI / 180.0);
  const double cos_same = std::cos(5.0 * M_PI / 180.0);
  // Directions: greedy, the largest planes first.
  std::vector<size_t> order(segments.planes.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return area[a] > area[b]; });
  struct Direction {
    Eigen::Vector3d seed, weighted_sum;
    double area;
    int planes;
  };
  std::vector<Direction> directions;
  for (size_t i : order) {
    Eigen::Vector3d n = segments.planes[i].normal.normalized();
    if (n.dot(h) < 0) n = -n;
    if (n.dot(h) < cos_max || !(area[i] > 0)) continue;
    auto same = std::find_if(directions.begin(), directions.end(),
                             [&](const Direction& d) { return d.seed.dot(n) >= cos_same; });
    if (same == directions.end()) {
      directions.push_back({n, Eigen::Vector3d::Zero(), 0.0, 0});
      same = directions.end() - 1;
    }
    same->weighted_sum += area[i] * n;
    same->area += area[i];
    ++same->planes;
  }
  if (directions.empty()) return std::nullopt;
  const Direction& best =
      *std::max_element(directions.begin(), directions.end(),
                        [](const Direction& a, const Direction& b) { return a.area < b.area; });
  UpEstimate e;
  e.up = best.weighted_sum.normalized();
  e.plane_area_m2 = best.area;
  e.planes = best.planes;
  e.angle_to_hint_deg = std::acos(std::clamp(e.up.dot(h), -1.0, 1.0)) * 180.0 / M_PI;
  return e;
}

}  // namespace scenelabel

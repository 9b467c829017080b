#include "scenelabel/recon/mesh_metrics.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "scenelabel/render/ray_caster.h"
#include "scenelabel/util/error.h"

namespace scenelabel {

namespace {

// Distance from each point to the nearest triangle of `surface`, in parallel.
std::vector<float> DistancesTo(const Mesh& surface, const std::vector<Eigen::Vector3f>& points) {
  RayCaster caster;
  caster.AddMesh(surface);
  caster.Commit();
  std::vector<float> distances(points.size());
  tbb::parallel_for(size_t{0}, points.size(),
                    [&](size_t k) { distances[k] = caster.Distance(points[k]); });
  return distances;
}

}  // namespace

MeshMetrics EvaluateMesh(const Mesh& mesh, const Mesh& reference, double threshold_m,
                         const PinholeCamera& camera, const std::vector<Rigid3d>& poses,
                         double max_depth_m) {
  SL_CHECK(!mesh.vertices.empty() && !reference.triangles.empty());
  MeshMetrics m;
  m.threshold_m = threshold_m;
  std::vector<float> acc = DistancesTo(reference, mesh.vertices);
  std::sort(acc.begin(), acc.end());
  double sum = 0;
  for (float a : acc) sum += a;
  m.accuracy_mean_m = sum / acc.size();
  m.accuracy_median_m = acc[acc.size() / 2];
  m.accuracy_p90_m = acc[acc.size() * 9 / 10];

  // Area-weighted samples on the reference, about four per cm^2 (at most 1M).
  std::vector<double> area(reference.triangles.size(), 0.0);
  double total = 0;
  for (size_t k = 0; k < reference.triangles.size(); ++k) {
    const auto& f = reference.triangles[k];
    const Eigen::Vector3d a = reference.vertices[f.x()].cast<double>();
    area[k] = 0.5 * (reference.vertices[f.y()].cast<double>() - a)
                        .cross(reference.vertices[f.z()].cast<double>() - a)
                        .norm();
    total += area[k];
  }
  SL_CHECK(total > 0);
  const size_t count = std::min<size_t>(1000000, std::max<size_t>(1000, size_t(total * 4e4)));
  std::mt19937 rng(7);
  std::discrete_distribution<size_t> pick(area.begin(), area.end());
  std::uniform_real_distribution<float> u(0.f, 1.f);
  std::vector<Eigen::Vector3f> all(count);
  for (auto& s : all) {
    const auto& f = reference.triangles[pick(rng)];
    float a = u(rng), b = u(rng);
    if (a + b > 1) {
      a = 1 - a;
      b = 1 - b;
    }
    s = reference.vertices[f.x()] + a * (reference.vertices[f.y()] - reference.vertices[f.x()]) +
        b * (reference.vertices[f.z()] - reference.vertices[f.x()]);
  }
  // Observed samples: in front of some camera, within max depth, and not occluded there.
  std::vector<char> seen(count, poses.empty() ? 1 : 0);
  if (!poses.empty()) {
    RayCaster caster;
    caster.AddMesh(reference);
    caster.Commit();
    HitImage hits;
    for (const Rigid3d& pose : poses) {
      caster.Render(camera, pose, &hits);
      const Rigid3d camera_from_world = pose.Inverse();
      tbb::parallel_for(size_t{0}, count, [&](size_t k) {
        if (seen[k]) return;
        const Eigen::Vector3d p = camera_from_world * all[k].cast<double>();
        if (p.z() <= 0.05 || p.z() > max_depth_m) return;
        const Eigen::Vector2d uv = camera.Project(p);
        const int col = static_cast<int>(std::lround(uv.x()));
        const int row = static_cast<int>(std::lround(uv.y()));
        if (col < 0 || row < 0 || col >= camera.width || row >= camera.height) return;
        const float z = hits.depth[hits.Index(row, col)];
        if (z > 0 && std::abs(z - p.z()) < 0.02 + 0.01 * p.z()) seen[k] = 1;
      });
    }
  }
  std::vector<Eigen::Vector3f> samples;
  for (size_t k = 0; k < count; ++k)
    if (seen[k]) samples.push_back(all[k]);
  m.observed_area_m2 = total * double(samples.size()) / double(count);
  if (samples.empty()) return m;
  const std::vector<float> comp = DistancesTo(mesh, samples);
  size_t close = 0;
  for (float d : comp) close += d <= threshold_m;
  m.completeness = double(close) / samples.size();
  m.samples = samples.size();
  return m;
}

}  // namespace scenelabel

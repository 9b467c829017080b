#include "scenelabel/segment/surface_graph.h"

#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <Eigen/Geometry>
#include <algorithm>

#include "scenelabel/util/error.h"

namespace scenelabel {
namespace {

// Per-triangle centroid, normal, area and colour.
void DescribeTriangles(const Mesh& mesh, SurfaceGraph* g) {
  const size_t n = mesh.triangles.size();
  g->centroid.resize(n);
  g->normal.resize(n);
  g->area.resize(n);
  if (mesh.HasColors()) g->color.resize(n);
  tbb::parallel_for(size_t{0}, n, [&](size_t t) {
    const Eigen::Vector3i& tri = mesh.triangles[t];
    const Eigen::Vector3f& a = mesh.vertices[tri.x()];
    const Eigen::Vector3f& b = mesh.vertices[tri.y()];
    const Eigen::Vector3f& c = mesh.vertices[tri.z()];
    g->centroid[t] = (a + b + c) / 3.0f;
    const Eigen::Vector3f cross = (b - a).cross(c - a);
    g->area[t] = 0.5f * cross.norm();
    Eigen::Vector3f normal = mesh.normals[tri.x()] + mesh.normals[tri.y()] + mesh.normals[tri.z()];
    if (normal.norm() < 1e-6f) normal = cross;
    g->normal[t] = normal.norm() > 0 ? normal.normalized() : Eigen::Vector3f::UnitY();
    if (!g->color.empty())
      g->color[t] = (mesh.colors[tri.x()] + mesh.colors[tri.y()] + mesh.colors[tri.z()]) / 3.0f;
  });
}

// Neighbours through shared edges, as compressed rows.
void ConnectTriangles(const Mesh& mesh, SurfaceGraph* g) {
  struct EdgeUse {
    uint64_t key;
    int32_t triangle;
    bool operator<(const EdgeUse& o) const {
      return key != o.key ? key < o.key : triangle < o.triangle;
    }
  };
  const size_t n = mesh.triangles.size();
  std::vector<EdgeUse> uses(3 * n);
  for (size_t t = 0; t < n; ++t) {
    for (int e = 0; e < 3; ++e) {
      const uint32_t u = static_cast<uint32_t>(mesh.triangles[t][e]);
      const uint32_t v = static_cast<uint32_t>(mesh.triangles[t][(e + 1) % 3]);
      uses[3 * t + e] = {(uint64_t{std::min(u, v)} << 32) | std::max(u, v),
                         static_cast<int32_t>(t)};
    }
  }
  tbb::parallel_sort(uses.begin(), uses.end());
  std::vector<std::pair<int32_t, int32_t>> pairs;
  for (size_t i = 0; i < uses.size();) {
    size_t j = i;
    while (j < uses.size() && uses[j].key == uses[i].key) ++j;
    for (size_t a = i; a < j; ++a)
      for (size_t b = a + 1; b < j; ++b)
        if (uses[a].triangle != uses[b].triangle) {
          pairs.emplace_back(uses[a].triangle, uses[b].triangle);
          pairs.emplace_back(uses[b].triangle, uses[a].triangle);
        }
    i = j;
  }
  tbb::parallel_sort(pairs.begin(), pairs.end());
  pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
  g->offsets.assign(n + 1, 0);
  for (const auto& p : pairs) ++g->offsets[p.first + 1];
  for (size_t t = 0; t < n; ++t) g->offsets[t + 1] += g->offsets[t];
  g->neighbors.resize(pairs.size());
  for (size_t i = 0; i < pairs.size(); ++i) g->neighbors[i] = pairs[i].second;
}

}  // namespace

SurfaceGraph BuildSurfaceGraph(const Mesh& mesh) {
  SL_CHECK(mesh.triangles.size() < (size_t{1} << 31));
  SurfaceGraph g;
  if (mesh.HasNormals()) {
    DescribeTriangles(mesh, &g);
  } else {
    Mesh with_normals = mesh;
    with_normals.ComputeVertexNormals();
    DescribeTriangles(with_normals, &g);
  }
  ConnectTriangles(mesh, &g);
  return g;
}

bool IsConcave(const SurfaceGraph& graph, int a, int b) {
  // On a convex surface the normals spread apart along the step from a to b.
  return (graph.normal[a] - graph.normal[b]).dot(graph.centroid[a] - graph.centroid[b]) < 0;
}

}  // namespace scenelabel

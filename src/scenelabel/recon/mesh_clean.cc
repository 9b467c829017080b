#include "scenelabel/recon/mesh_clean.h"

#include <open3d/geometry/TriangleMesh.h>

#include <numeric>
#include <vector>

#include "scenelabel/util/error.h"

namespace scenelabel {

namespace {

int Find(std::vector<int>& parent, int x) {
  while (parent[x] != x) {
    parent[x] = parent[parent[x]];
    x = parent[x];
  }
  return x;
}

}  // namespace

MeshCleanStats RemoveSmallComponents(Mesh* mesh, size_t min_triangles) {
  SL_CHECK(mesh != nullptr);
  MeshCleanStats stats;
  const int nv = static_cast<int>(mesh->vertices.size());
  std::vector<int> parent(nv);
  std::iota(parent.begin(), parent.end(), 0);
  for (const auto& t : mesh->triangles) {
    const int a = Find(parent, t.x()), b = Find(parent, t.y()), c = Find(parent, t.z());
    parent[b] = a;
    parent[Find(parent, c)] = a;
  }
  std::vector<size_t> count(nv, 0);
  for (const auto& t : mesh->triangles) ++count[Find(parent, t.x())];
  for (int v = 0; v < nv; ++v) stats.components += count[v] > 0;
  std::vector<char> keep(mesh->triangles.size(), 1);
  std::vector<char> removed_root(nv, 0);
  for (size_t t = 0; t < mesh->triangles.size(); ++t) {
    const int root = Find(parent, mesh->triangles[t].x());
    if (count[root] >= min_triangles) continue;
    keep[t] = 0;
    ++stats.removed_triangles;
    if (!removed_root[root]) {
      removed_root[root] = 1;
      ++stats.removed_components;
    }
  }
  if (stats.removed_triangles > 0) *mesh = mesh->SelectTriangles(keep);
  return stats;
}

Mesh SimplifyMesh(const Mesh& mesh, size_t target_triangles, double max_error_m) {
  if (mesh.triangles.size() <= target_triangles) return mesh;
  open3d::geometry::TriangleMesh o3d;
  o3d.vertices_.reserve(mesh.vertices.size());
  for (const Eigen::Vector3f& v : mesh.vertices) o3d.vertices_.push_back(v.cast<double>());
  if (mesh.HasColors())
    for (const Eigen::Vector3f& c : mesh.colors) o3d.vertex_colors_.push_back(c.cast<double>());
  for (const Eigen::Vector3i& t : mesh.triangles) o3d.triangles_.push_back(t);
  // Open3D's error is the quadric (a squared distance).
  const auto simple = o3d.SimplifyQuadricDecimation(static_cast<int>(target_triangles),
                                                    max_error_m * max_error_m, 1.0);
  Mesh out;
  for (const Eigen::Vector3d& v : simple->vertices_) out.vertices.push_back(v.cast<float>());
  if (simple->HasVertexColors())
    for (const Eigen::Vector3d& c : simple->vertex_colors_) out.colors.push_back(c.cast<float>());
  for (const Eigen::Vector3i& t : simple->triangles_) out.triangles.push_back(t);
  // Collapses leave vertices no triangle uses; drop them.
  std::vector<char> keep(out.triangles.size(), 1);
  out = out.SelectTriangles(keep);
  out.ComputeVertexNormals();
  return out;
}

}  // namespace scenelabel

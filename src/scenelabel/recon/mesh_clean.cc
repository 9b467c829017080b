#include "scenelabel/recon/mesh_clean.h"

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

}  // namespace scenelabel

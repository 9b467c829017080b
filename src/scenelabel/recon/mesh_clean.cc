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
  std::vector<Eigen::Vector3i> kept;
  kept.reserve(mesh->triangles.size());
  std::vector<char> removed_root(nv, 0);
  for (const auto& t : mesh->triangles) {
    const int root = Find(parent, t.x());
    if (count[root] >= min_triangles) {
      kept.push_back(t);
    } else {
      ++stats.removed_triangles;
      if (!removed_root[root]) {
        removed_root[root] = 1;
        ++stats.removed_components;
      }
    }
  }
  if (stats.removed_triangles == 0) return stats;
  // Compact the vertices.
  std::vector<int> remap(nv, -1);
  Mesh out;
  const bool normals = mesh->HasNormals(), colors = mesh->HasColors();
  for (auto& t : kept) {
    for (int k = 0; k < 3; ++k) {
      int& r = remap[t[k]];
      if (r < 0) {
        r = static_cast<int>(out.vertices.size());
        out.vertices.push_back(mesh->vertices[t[k]]);
        if (normals) out.normals.push_back(mesh->normals[t[k]]);
        if (colors) out.colors.push_back(mesh->colors[t[k]]);
      }
      t[k] = r;
    }
  }
  out.triangles = std::move(kept);
  *mesh = std::move(out);
  return stats;
}

}  // namespace scenelabel

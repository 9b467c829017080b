#include "scenelabel/geometry/mesh.h"

#include <Eigen/Geometry>

#include "scenelabel/util/error.h"

namespace scenelabel {

Mesh Mesh::SelectTriangles(const std::vector<char>& keep) const {
  SL_CHECK(keep.size() == triangles.size());
  Mesh out;
  std::vector<int> remap(vertices.size(), -1);
  const bool with_normals = HasNormals(), with_colors = HasColors();
  for (size_t t = 0; t < triangles.size(); ++t) {
    if (!keep[t]) continue;
    Eigen::Vector3i tri;
    for (int k = 0; k < 3; ++k) {
      const int v = triangles[t][k];
      int& r = remap[v];
      if (r < 0) {
        r = static_cast<int>(out.vertices.size());
        out.vertices.push_back(vertices[v]);
        if (with_normals) out.normals.push_back(normals[v]);
        if (with_colors) out.colors.push_back(colors[v]);
      }
      tri[k] = r;
    }
    out.triangles.push_back(tri);
  }
  return out;
}

void Mesh::Append(const Mesh& other) {
  const int offset = static_cast<int>(vertices.size());
  const bool keep_normals = HasNormals() || vertices.empty();
  const bool keep_colors = HasColors() || vertices.empty();
  vertices.insert(vertices.end(), other.vertices.begin(), other.vertices.end());
  if (keep_normals && other.HasNormals()) {
    normals.insert(normals.end(), other.normals.begin(), other.normals.end());
  } else {
    normals.clear();
  }
  if (keep_colors && other.HasColors()) {
    colors.insert(colors.end(), other.colors.begin(), other.colors.end());
  } else {
    colors.clear();
  }
  for (const Eigen::Vector3i& t : other.triangles) triangles.push_back(t.array() + offset);
}

void Mesh::ComputeVertexNormals() {
  std::vector<Eigen::Vector3d> sum(vertices.size(), Eigen::Vector3d::Zero());
  for (const Eigen::Vector3i& t : triangles) {
    const Eigen::Vector3d a = vertices[t[0]].cast<double>();
    const Eigen::Vector3d b = vertices[t[1]].cast<double>();
    const Eigen::Vector3d c = vertices[t[2]].cast<double>();
    const Eigen::Vector3d n = (b - a).cross(c - a);
    for (int k = 0; k < 3; ++k) sum[t[k]] += n;
  }
  normals.resize(vertices.size());
  for (size_t i = 0; i < vertices.size(); ++i) {
    const double len = sum[i].norm();
    normals[i] = len > 0 ? (sum[i] / len).cast<float>() : Eigen::Vector3f(0, 0, 1);
  }
}

}  // namespace scenelabel

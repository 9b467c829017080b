#include "scenelabel/geometry/mesh.h"

#include <Eigen/Geometry>

namespace scenelabel {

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

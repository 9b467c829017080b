// Triangle meshes and point clouds as plain arrays, the type every layer above io sees.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

namespace scenelabel {

struct Mesh {
  std::vector<Eigen::Vector3f> vertices;   // metres, scene frame
  std::vector<Eigen::Vector3f> normals;    // empty or one per vertex, unit length
  std::vector<Eigen::Vector3f> colors;     // empty or one per vertex, RGB in [0, 1]
  std::vector<Eigen::Vector3i> triangles;  // vertex indices, counter-clockwise seen from outside

  bool HasNormals() const { return !normals.empty() && normals.size() == vertices.size(); }
  bool HasColors() const { return !colors.empty() && colors.size() == vertices.size(); }
  // Appends `other`, offsetting its triangle indices.
  void Append(const Mesh& other);
  // The triangles with keep[t] set, with only the vertices they use (normals, colours kept).
  Mesh SelectTriangles(const std::vector<char>& keep) const;
  // Recomputes per-vertex normals as area-weighted face normals.
  void ComputeVertexNormals();
};

struct PointCloud {
  std::vector<Eigen::Vector3f> points;
  std::vector<Eigen::Vector3f> normals;
  std::vector<Eigen::Vector3f> colors;
};

}  // namespace scenelabel

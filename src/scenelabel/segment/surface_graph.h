// The scene mesh as a graph of triangles: two triangles are neighbours when they share an edge.
// What the segmentation steps walk over (support_surfaces.h, ownership.h): per triangle its
// centroid, a smooth normal (the mean of its vertex normals), its area and mean colour.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "scenelabel/geometry/mesh.h"

namespace scenelabel {

struct SurfaceGraph {
  std::vector<Eigen::Vector3f> centroid;
  std::vector<Eigen::Vector3f> normal;  // unit; the mean of the vertex normals
  std::vector<float> area;              // m^2
  std::vector<Eigen::Vector3f> color;   // mean vertex colour, empty when the mesh has none
  // Neighbours of triangle t: neighbors[offsets[t]] .. neighbors[offsets[t + 1] - 1].
  std::vector<int32_t> offsets;
  std::vector<int32_t> neighbors;

  int size() const { return static_cast<int>(centroid.size()); }
  const int32_t* begin(int t) const { return neighbors.data() + offsets[t]; }
  const int32_t* end(int t) const { return neighbors.data() + offsets[t + 1]; }
};

// Builds the graph (vertex normals are computed when the mesh has none). Triangles meeting at a
// non-manifold edge are all neighbours of each other.
SurfaceGraph BuildSurfaceGraph(const Mesh& mesh);

// Whether the edge between neighbours a and b folds inwards (a valley, as where an object meets
// the floor or its neighbour) rather than outwards (a ridge).
bool IsConcave(const SurfaceGraph& graph, int a, int b);

}  // namespace scenelabel

// Mesh clean-up after marching cubes: small disconnected pieces (noise floaters) are removed;
// decimation for meshes finer than their use needs.
#pragma once

#include <cstddef>

#include "scenelabel/geometry/mesh.h"

namespace scenelabel {

struct MeshCleanStats {
  size_t components = 0;          // connected pieces before
  size_t removed_components = 0;  // pieces removed
  size_t removed_triangles = 0;
};

// Removes connected components (triangles sharing vertices) with fewer than `min_triangles`
// triangles, and the vertices no triangle uses any more.
MeshCleanStats RemoveSmallComponents(Mesh* mesh, size_t min_triangles);

// Quadric edge-collapse decimation (Garland-Heckbert, Open3D's implementation) down to about
// `target_triangles`, never moving the surface by more than about `max_error_m`. Normals are
// recomputed; colours are kept per vertex.
Mesh SimplifyMesh(const Mesh& mesh, size_t target_triangles, double max_error_m);

}  // namespace scenelabel

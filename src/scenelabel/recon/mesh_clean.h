// Mesh clean-up after marching cubes: small disconnected pieces (noise floaters) are removed.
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

}  // namespace scenelabel

#include "testing/meshes.h"

#include <cmath>

namespace scenelabel::testing {

Mesh HeightField(const std::function<float(float, float)>& height,
                 const std::function<Eigen::Vector3f(float, float)>& colour, float x0, float x1,
                 float z0, float z1, float step) {
  Mesh mesh;
  const int nx = static_cast<int>(std::lround((x1 - x0) / step)) + 1;
  const int nz = static_cast<int>(std::lround((z1 - z0) / step)) + 1;
  for (int j = 0; j < nz; ++j) {
    for (int i = 0; i < nx; ++i) {
      const float x = x0 + step * static_cast<float>(i), z = z0 + step * static_cast<float>(j);
      mesh.vertices.emplace_back(x, height(x, z), z);
      mesh.colors.push_back(colour(x, z));
    }
  }
  for (int j = 0; j + 1 < nz; ++j) {
    for (int i = 0; i + 1 < nx; ++i) {
      const int a = j * nx + i, b = a + 1, c = a + nx, d = c + 1;
      mesh.triangles.emplace_back(a, c, b);  // counter-clockwise seen from above
      mesh.triangles.emplace_back(b, c, d);
    }
  }
  mesh.ComputeVertexNormals();
  return mesh;
}

}  // namespace scenelabel::testing

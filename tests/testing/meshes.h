// Test meshes: welded surfaces, connected like a fused scene mesh.
#pragma once

#include <functional>

#include "scenelabel/geometry/mesh.h"

namespace scenelabel::testing {

// A welded height field y = height(x, z) over [x0, x1] x [z0, z1] on a grid of `step`, coloured
// by colour(x, z), with vertex normals: a floor with blocks standing on it as one surface.
Mesh HeightField(const std::function<float(float, float)>& height,
                 const std::function<Eigen::Vector3f(float, float)>& colour, float x0, float x1,
                 float z0, float z1, float step);

}  // namespace scenelabel::testing

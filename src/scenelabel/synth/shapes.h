// Triangle meshes of simple solids for synthetic scenes. Each is built in its own frame with the
// base on the plane y = 0 and +y up, outward-facing counter-clockwise triangles.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "scenelabel/geometry/mesh.h"
#include "scenelabel/geometry/rigid3d.h"

namespace scenelabel {

// An axis-aligned box of full extents `size` (x, y, z), base on y = 0, centred in x and z.
Mesh MakeBox(const Eigen::Vector3f& size);

// A solid of revolution about +y: profile points (radius, height) from bottom to top; closed with
// discs at both ends when the end radius is > 0.
Mesh MakeLathe(const std::vector<Eigen::Vector2f>& profile, int segments);

// A superellipsoid with semi-axes `radii` (x, y, z) and roundness exponent e (1 = ellipsoid,
// smaller = boxier), base on y = 0.
Mesh MakeSuperellipsoid(const Eigen::Vector3f& radii, float exponent, int segments);

// A prism: the convex polygon `profile` (x, y, counter-clockwise seen from +z) extruded over
// z in [-depth/2, depth/2], with both end caps.
Mesh MakePrism(const std::vector<Eigen::Vector2f>& profile, float depth);

// A closed cylinder of `radius` from point a to point b.
Mesh MakeCylinder(const Eigen::Vector3f& a, const Eigen::Vector3f& b, float radius, int segments);

// An axis-aligned box of full extents `size` centred at `center` (x, z) with its base at center.y.
Mesh MakeBoxAt(const Eigen::Vector3f& size, const Eigen::Vector3f& center);

// Applies a rigid transform to the vertices of a mesh (normals are recomputed by callers).
void TransformMesh(const Rigid3d& target_from_mesh, Mesh* mesh);

}  // namespace scenelabel

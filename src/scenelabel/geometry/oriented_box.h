// An oriented 3D box: centre, rotation world_from_box and full extents along the box axes.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>

#include "scenelabel/geometry/rigid3d.h"

namespace scenelabel {

struct OrientedBox {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();  // world_from_box
  Eigen::Vector3d dimensions = Eigen::Vector3d::Zero();          // full extents, metres

  Rigid3d WorldFromBox() const { return Rigid3d(rotation, center); }

  // Corner i has box-frame coordinates (±dx/2, ±dy/2, ±dz/2) with the sign of axis a taken from
  // bit a of i (bit set = +): corner 0 = (-,-,-), corner 7 = (+,+,+).
  std::array<Eigen::Vector3d, 8> Corners() const;

  bool Contains(const Eigen::Vector3d& point_in_world, double margin = 0.0) const;
  // Whether the triangle (world frame) meets the box grown by `margin` (separating axis test).
  bool MeetsTriangle(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                     double margin = 0.0) const;
  // Bounds along the world axes.
  Eigen::AlignedBox3d WorldBounds(double margin = 0.0) const;
  double Volume() const { return dimensions.prod(); }
};

// A right-handed rotation whose y axis is `up` and whose x axis is x_hint made horizontal (any
// horizontal direction when x_hint is vertical): the rotation of an upright box.
Eigen::Quaterniond UprightRotation(const Eigen::Vector3d& up, const Eigen::Vector3d& x_hint);

}  // namespace scenelabel

#include "scenelabel/geometry/oriented_box.h"

#include <algorithm>
#include <cmath>

namespace scenelabel {

std::array<Eigen::Vector3d, 8> OrientedBox::Corners() const {
  std::array<Eigen::Vector3d, 8> corners;
  const Eigen::Matrix3d r = rotation.toRotationMatrix();
  for (int i = 0; i < 8; ++i) {
    const Eigen::Vector3d sign((i & 1) ? 1.0 : -1.0, (i & 2) ? 1.0 : -1.0, (i & 4) ? 1.0 : -1.0);
    corners[i] = center + r * (0.5 * dimensions.cwiseProduct(sign));
  }
  return corners;
}

bool OrientedBox::Contains(const Eigen::Vector3d& point_in_world, double margin) const {
  const Eigen::Vector3d local = rotation.conjugate() * (point_in_world - center);
  return (local.cwiseAbs().array() <= (0.5 * dimensions).array() + margin).all();
}

bool OrientedBox::MeetsTriangle(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                const Eigen::Vector3d& c, double margin) const {
  const Eigen::Quaterniond box_from_world = rotation.conjugate();
  const Eigen::Vector3d v[3] = {box_from_world * (a - center), box_from_world * (b - center),
                                box_from_world * (c - center)};
  const Eigen::Vector3d half = 0.5 * dimensions + Eigen::Vector3d::Constant(margin);
  const Eigen::Vector3d e[3] = {v[1] - v[0], v[2] - v[1], v[0] - v[2]};
  auto separated = [&](const Eigen::Vector3d& axis) {
    const double p0 = axis.dot(v[0]), p1 = axis.dot(v[1]), p2 = axis.dot(v[2]);
    const double r = half.x() * std::abs(axis.x()) + half.y() * std::abs(axis.y()) +
                     half.z() * std::abs(axis.z());
    return std::min({p0, p1, p2}) > r || std::max({p0, p1, p2}) < -r;
  };
  // Box axes, triangle normal, then the nine edge-axis cross products.
  for (int i = 0; i < 3; ++i)
    if (separated(Eigen::Vector3d::Unit(i))) return false;
  if (separated(e[0].cross(e[1]))) return false;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      if (separated(Eigen::Vector3d::Unit(i).cross(e[j]))) return false;
  return true;
}

Eigen::AlignedBox3d OrientedBox::WorldBounds(double margin) const {
  const Eigen::Vector3d extent = rotation.toRotationMatrix().cwiseAbs() * (0.5 * dimensions) +
                                 Eigen::Vector3d::Constant(margin);
  return Eigen::AlignedBox3d(center - extent, center + extent);
}

Eigen::Quaterniond UprightRotation(const Eigen::Vector3d& up, const Eigen::Vector3d& x_hint) {
  const Eigen::Vector3d y = up.normalized();
  Eigen::Vector3d x = x_hint - x_hint.dot(y) * y;
  if (x.norm() < 1e-9) x = y.unitOrthogonal();
  x.normalize();
  Eigen::Matrix3d r;
  r.col(0) = x;
  r.col(1) = y;
  r.col(2) = x.cross(y);
  return Eigen::Quaterniond(r).normalized();
}

}  // namespace scenelabel

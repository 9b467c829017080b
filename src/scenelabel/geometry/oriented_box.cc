#include "scenelabel/geometry/oriented_box.h"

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

}  // namespace scenelabel

// A plane n . p = offset with a unit normal.
#pragma once

#include <Eigen/Core>

namespace scenelabel {

struct Plane {
  Eigen::Vector3d normal = Eigen::Vector3d::UnitY();  // unit
  double offset = 0.0;                                // normal . p = offset on the plane
  double Distance(const Eigen::Vector3d& p) const { return normal.dot(p) - offset; }
};

// The least-squares plane of points with this mean and covariance (about the mean, any scale),
// its normal on the side of `reference`.
Plane PlaneFromMoments(const Eigen::Vector3d& mean, const Eigen::Matrix3d& covariance,
                       const Eigen::Vector3d& reference);

}  // namespace scenelabel

#include "scenelabel/geometry/plane.h"

#include <Eigen/Eigenvalues>

namespace scenelabel {

Plane PlaneFromMoments(const Eigen::Vector3d& mean, const Eigen::Matrix3d& covariance,
                       const Eigen::Vector3d& reference) {
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(covariance);
  Plane plane;
  plane.normal = eig.eigenvectors().col(0).normalized();
  if (plane.normal.dot(reference) < 0) plane.normal = -plane.normal;
  plane.offset = plane.normal.dot(mean);
  return plane;
}

}  // namespace scenelabel

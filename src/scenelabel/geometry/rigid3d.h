// Rigid transforms. Names say what they map: world_from_camera maps camera coordinates to world.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace scenelabel {

// A rotation (unit quaternion) and translation: x_target = rotation * x_source + translation.
struct Rigid3d {
  Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();

  Rigid3d() = default;
  Rigid3d(const Eigen::Quaterniond& r, const Eigen::Vector3d& t) : rotation(r), translation(t) {}

  // From a 4x4 matrix whose top-left 3x3 is a rotation; the rotation is re-orthonormalised.
  static Rigid3d FromMatrix(const Eigen::Matrix4d& matrix);
  Eigen::Matrix4d ToMatrix() const;

  Rigid3d Inverse() const;
  Eigen::Vector3d operator*(const Eigen::Vector3d& point) const {
    return rotation * point + translation;
  }
  Rigid3d operator*(const Rigid3d& other) const {
    return Rigid3d(rotation * other.rotation, rotation * other.translation + translation);
  }
};

// How far `matrix`'s top-left 3x3 is from a rotation: max |R^T R - I| entry, and |det - 1|.
double RotationError(const Eigen::Matrix3d& matrix);

// Angle of the relative rotation between two transforms, radians.
double RotationAngle(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b);

}  // namespace scenelabel

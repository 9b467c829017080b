// Pinhole camera intrinsics. Pixel convention (OpenCV, ARKit, Open3D): the centre of pixel
// (col, row) projects to (u, v) = (col, row); its area spans [col - 0.5, col + 0.5).
#pragma once

#include <Eigen/Core>

namespace scenelabel {

struct PinholeCamera {
  int width = 0;
  int height = 0;
  double fx = 0, fy = 0, cx = 0, cy = 0;

  Eigen::Matrix3d K() const;

  // point_in_camera (OpenCV axes, z forward) -> pixel (u, v). z must be > 0.
  Eigen::Vector2d Project(const Eigen::Vector3d& point_in_camera) const {
    return {fx * point_in_camera.x() / point_in_camera.z() + cx,
            fy * point_in_camera.y() / point_in_camera.z() + cy};
  }
  // pixel (u, v) at depth z (metres along the optical axis) -> point in camera.
  Eigen::Vector3d Unproject(const Eigen::Vector2d& pixel, double z) const {
    return {(pixel.x() - cx) / fx * z, (pixel.y() - cy) / fy * z, z};
  }

  // The same camera for an image resized to new_width x new_height. Because pixel centres sit at
  // integer coordinates, the principal point maps as c' = (c + 0.5) * s - 0.5.
  PinholeCamera Scaled(int new_width, int new_height) const;

  bool IsValid() const;
};

}  // namespace scenelabel

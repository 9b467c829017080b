// The per-frame text files of SUN RGB-D's 3D detection exports (mmdetection3d's layout):
// calib/<stem>.txt and label/<stem>.txt, as the dataset defines them. Upright depth coordinates
// are x right, y forward, z up: Rtilt times the depth coordinates, which are the camera's
// (x, z, -y) in OpenCV axes.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <vector>

#include "scenelabel/geometry/pinhole_camera.h"

namespace scenelabel {

struct SunRgbdCalib {
  Eigen::Matrix3d tilt = Eigen::Matrix3d::Identity();  // Rtilt
  PinholeCamera camera;  // fx, fy, cx, cy from K; width and height 0 (the image's, not K's)
};

// Two rows of nine numbers, each matrix column-major: Rtilt (a rotation) and K (positive focal
// lengths, K[2][2] = 1). Throws InputError naming the file.
SunRgbdCalib ReadSunRgbdCalib(const std::filesystem::path& path);

// One hand-made box: the class, the 2D box (x, y, width, height in pixels), the centroid in
// upright depth coordinates, the half sizes along the box's width (its y), length (its x) and
// height (its z) axes, and the heading: the (cos, sin) direction of the box's x axis.
struct SunRgbdLabel {
  std::string class_name;
  Eigen::Vector4d box_2d = Eigen::Vector4d::Zero();
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  Eigen::Vector3d half_width_length_height = Eigen::Vector3d::Zero();
  Eigen::Vector2d heading = Eigen::Vector2d::UnitX();  // unit
};

// One box per line (empty lines skipped): the name and 12 finite numbers, positive half sizes
// under 100 m, a heading that is not zero. Throws InputError naming the file and line.
std::vector<SunRgbdLabel> ReadSunRgbdLabels(const std::filesystem::path& path);

}  // namespace scenelabel

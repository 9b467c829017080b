// Files of a raw Stray Scanner capture (FORMATS.md §1) other than the pose file (poses.h).
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <vector>

namespace scenelabel {

// camera_matrix.csv: 3 lines "fx, 0.0, cx" / "0.0, fy, cy" / "0.0, 0.0, 1.0" for the full video
// resolution. Throws InputError unless it is a 3x3 pinhole matrix.
Eigen::Matrix3d ReadCameraMatrixCsv(const std::filesystem::path& path);
void WriteCameraMatrixCsv(const std::filesystem::path& path, const Eigen::Matrix3d& k);

struct ImuSample {
  double timestamp = 0.0;
  Eigen::Vector3d acceleration_g = Eigen::Vector3d::Zero();    // units of g, device frame
  Eigen::Vector3d angular_velocity = Eigen::Vector3d::Zero();  // rad/s, device frame
};
// imu.csv: "timestamp, a_x, a_y, a_z, alpha_x, alpha_y, alpha_z".
void WriteImuCsv(const std::filesystem::path& path, const std::vector<ImuSample>& samples);

}  // namespace scenelabel

// Pose files: frames.csv of a scene, odometry.csv of a Stray capture, trajectory.log (Open3D /
// Redwood log) and TUM trajectories. All poses are world_from_camera, OpenCV camera axes.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "scenelabel/geometry/rigid3d.h"

namespace scenelabel {

struct FrameRecord {
  double timestamp = 0.0;  // seconds
  int frame = 0;           // frame index, the stem of the image files
  Rigid3d world_from_camera;
};

// Quaternions whose norm is further than this from 1 are rejected as malformed.
inline constexpr double kUnitQuaternionTolerance = 1e-3;

// Builds a pose from x, y, z, qx, qy, qz, qw text fields. Throws InputError(path, where, ...)
// when a field is not a finite number or the quaternion is not unit length.
Rigid3d ParsePoseFields(const std::vector<std::string>& fields, size_t first,
                        const std::string& path, const std::string& where);

// frames.csv: header "timestamp,frame,x,y,z,qx,qy,qz,qw". Frame indices must increase.
std::vector<FrameRecord> ReadFramesCsv(const std::filesystem::path& path);
void WriteFramesCsv(const std::filesystem::path& path, const std::vector<FrameRecord>& frames);

// Stray odometry.csv: "timestamp, frame, x, y, z, qx, qy, qz, qw" (extra trailing columns are
// allowed) or, before app 1.2, 7 columns x..qw with no header names for time or frame; then the
// frame is the row index and timestamp = row / fps.
std::vector<FrameRecord> ReadStrayOdometry(const std::filesystem::path& path, double fps);
void WriteStrayOdometry(const std::filesystem::path& path, const std::vector<FrameRecord>& frames);

// trajectory.log: per pose a line "id id next" then 4 rows of the 4x4 matrix.
std::vector<Rigid3d> ReadTrajectoryLog(const std::filesystem::path& path);
void WriteTrajectoryLog(const std::filesystem::path& path, const std::vector<Rigid3d>& poses);

// TUM text trajectory: "timestamp tx ty tz qx qy qz qw" lines, '#' comments.
struct StampedPose {
  double timestamp = 0.0;
  Rigid3d world_from_camera;
};
std::vector<StampedPose> ReadTumTrajectory(const std::filesystem::path& path);
void WriteTumTrajectory(const std::filesystem::path& path, const std::vector<StampedPose>& poses);

// Pose at time t by linear/slerp interpolation; nullopt when t is outside the covered span or the
// nearest samples are more than max_gap seconds apart.
std::optional<Rigid3d> InterpolatePose(const std::vector<StampedPose>& poses, double t,
                                       double max_gap);

// A 4x4 matrix given as 16 numbers in rows (7-Scenes pose.txt); throws when the top-left 3x3 is
// not a rotation or the last row is not 0 0 0 1.
Rigid3d ParsePoseMatrix(const std::vector<double>& values, const std::string& path,
                        const std::string& where);

}  // namespace scenelabel

// Handheld-like camera paths around the objects, and phone-VIO-like drift on top of them.
#pragma once

#include <cstdint>
#include <vector>

#include "scenelabel/geometry/rigid3d.h"
#include "scenelabel/io/stray_capture.h"

namespace scenelabel {

struct TrajectoryOptions {
  uint64_t seed = 0;
  int frames = 300;
  double fps = 30.0;
  double path_length_m = 4.5;  // walked along the arc
  double radius_m = 1.35;      // distance from the object cluster
  double eye_height_m = 1.25;
  // What the walk goes around and looks at (floor frame).
  double center_x = 0.0, center_z = 0.0;
  double target_height_m = 0.25;
  // Where the arc lies: centred on this direction (radians from +x towards +z) and at most
  // max_sweep wide; max_sweep = 0 starts at a random angle and sweeps what the length gives.
  double arc_center = 0.0;
  double max_sweep = 0.0;
};

// world_from_camera (OpenCV axes) in the floor frame (y up, objects around the origin).
std::vector<Rigid3d> MakeHandheldTrajectory(const TrajectoryOptions& options);

struct DriftOptions {
  uint64_t seed = 0;
  double scale_error = 0.01;         // relative; its sign is drawn at random
  double yaw_drift_deg_per_m = 0.5;  // about gravity, accumulating with distance walked
  double position_noise_m = 0.0002;  // random walk per frame
  // ARKit-like errors on top: a velocity bias that wanders (random walk, m/s per sqrt(s)) and
  // relocalisation jumps, sudden position steps of jump_min_m..jump_max_m at random frames.
  double velocity_bias_walk = 0.0;
  int jumps = 0;
  double jump_min_m = 0.01, jump_max_m = 0.03;
  double fps = 30.0;
};

// Phone-odometry-like poses: the increments of the true poses, scaled and rotated about gravity
// by an error that grows with the distance walked. Frame 0 keeps its true pose.
std::vector<Rigid3d> AddVioDrift(const std::vector<Rigid3d>& world_from_camera,
                                 const DriftOptions& options);

// IMU samples (acceleration in g including gravity, angular velocity in rad/s, camera frame) at
// the frame times, from finite differences of the true poses.
std::vector<ImuSample> SimulateImu(const std::vector<Rigid3d>& world_from_camera, double fps);

}  // namespace scenelabel

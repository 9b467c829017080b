// Trajectory accuracy: ATE (as given, after a rigid fit, after a similarity fit) and RPE per metre
// and per second, for trajectory.log, frames.csv-style CSV and TUM text trajectories.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "scenelabel/geometry/rigid3d.h"

namespace scenelabel {

struct TimedPose {
  std::optional<double> timestamp;  // seconds
  std::optional<int> frame;         // frame index
  Rigid3d world_from_camera;
};

struct Trajectory {
  std::string path;
  std::vector<TimedPose> poses;
};

// Reads a scene folder (scene/trajectory.log with frames.csv's frames and times), a scene's
// trajectory.log (frames from ../frames.csv when the counts agree), a CSV with header
// "timestamp,frame,x,y,z,qx,qy,qz,qw", or a TUM text trajectory. Throws InputError.
Trajectory ReadTrajectory(const std::filesystem::path& path);

struct TrajectoryEvalOptions {
  double max_time_difference = 0.02;  // seconds, for timestamp association
  double rpe_distance_m = 1.0;        // segment length for RPE per metre
  double rpe_seconds = 1.0;           // segment duration for RPE per second

  void Validate() const;  // throws OptionError naming the field
};

struct TrajectoryMetrics {
  int matched = 0;
  std::string association;  // "frame", "timestamp" or "index"
  double ate_rmse_m = 0;    // in the given frames
  double ate_mean_m = 0;
  double ate_max_m = 0;
  double ate_rigid_rmse_m = 0;  // after the best rigid fit of estimated onto truth
  double ate_sim_rmse_m = 0;    // after the best similarity fit
  double sim_scale = 1;
  double path_length_m = 0;  // of the matched ground truth
  // RPE: RMSE over segments of the relative error divided by the segment's length or duration;
  // absent when no segment is long enough.
  std::optional<double> rpe_trans_per_m, rpe_rot_deg_per_m;
  std::optional<double> rpe_trans_m_per_s, rpe_rot_deg_per_s;
};

TrajectoryMetrics EvaluateTrajectory(const Trajectory& estimated, const Trajectory& truth,
                                     const TrajectoryEvalOptions& options = {});

}  // namespace scenelabel

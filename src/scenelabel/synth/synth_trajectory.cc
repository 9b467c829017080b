#include "scenelabel/synth/synth_trajectory.h"

#include <cmath>
#include <random>

namespace scenelabel {
namespace {

Rigid3d LookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target) {
  const Eigen::Vector3d forward = (target - eye).normalized();
  const Eigen::Vector3d right = forward.cross(Eigen::Vector3d::UnitY()).normalized();
  const Eigen::Vector3d down = forward.cross(right);
  Eigen::Matrix3d r;
  r.col(0) = right;
  r.col(1) = down;
  r.col(2) = forward;
  return Rigid3d(Eigen::Quaterniond(r).normalized(), eye);
}

}  // namespace

std::vector<Rigid3d> MakeHandheldTrajectory(const TrajectoryOptions& o) {
  std::mt19937_64 rng(o.seed * 104729 + 3);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  double start_angle = 2 * M_PI * u(rng);
  double sweep = o.path_length_m / o.radius_m;  // radians along the arc
  if (o.max_sweep > 0 && sweep > o.max_sweep) sweep = o.max_sweep;
  if (o.max_sweep > 0) start_angle = o.arc_center - sweep / 2;
  // Smooth hand motion: a few sinusoids with random phases.
  double phase[6];
  for (double& p : phase) p = 2 * M_PI * u(rng);
  std::vector<Rigid3d> poses;
  for (int i = 0; i < o.frames; ++i) {
    const double s = o.frames > 1 ? static_cast<double>(i) / (o.frames - 1) : 0.0;
    const double t = i / o.fps;
    const double a = start_angle + sweep * s;
    const double radius = o.radius_m * (1.0 + 0.08 * std::sin(2 * M_PI * s + phase[0]));
    const Eigen::Vector3d eye(
        o.center_x + radius * std::cos(a) + 0.01 * std::sin(2.3 * t + phase[1]),
        o.eye_height_m + 0.08 * std::sin(2 * M_PI * 1.3 * s + phase[2]) +
            0.005 * std::sin(3.1 * t + phase[3]),
        o.center_z + radius * std::sin(a) + 0.01 * std::sin(1.7 * t + phase[4]));
    const Eigen::Vector3d target(o.center_x + 0.12 * std::sin(2 * M_PI * 0.8 * s + phase[5]),
                                 o.target_height_m,
                                 o.center_z + 0.12 * std::cos(2 * M_PI * 0.6 * s + phase[1]));
    Rigid3d pose = LookAt(eye, target);
    // A little roll, as hands do.
    const double roll = 0.04 * std::sin(2 * M_PI * 0.9 * s + phase[3]);
    pose.rotation =
        pose.rotation * Eigen::Quaterniond(Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitZ()));
    poses.push_back(pose);
  }
  return poses;
}

std::vector<Rigid3d> AddVioDrift(const std::vector<Rigid3d>& truth, const DriftOptions& o) {
  std::mt19937_64 rng(o.seed * 15485863 + 11);
  std::normal_distribution<double> n(0.0, 1.0);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double scale = 1.0 + (u(rng) < 0.5 ? -1.0 : 1.0) * o.scale_error * (0.7 + 0.6 * u(rng));
  const double yaw_rate =
      (u(rng) < 0.5 ? -1.0 : 1.0) * o.yaw_drift_deg_per_m * (0.7 + 0.6 * u(rng)) * M_PI / 180.0;
  std::vector<Rigid3d> out;
  out.reserve(truth.size());
  if (truth.empty()) return out;
  out.push_back(truth.front());
  // Relocalisation jumps at random frames after the first second.
  std::vector<size_t> jump_at;
  for (int j = 0; j < o.jumps && truth.size() > 60; ++j)
    jump_at.push_back(30 + static_cast<size_t>(u(rng) * (truth.size() - 31)));
  const double dt = 1.0 / o.fps;
  double walked = 0.0;
  Eigen::Vector3d position = truth.front().translation;
  Eigen::Vector3d bias = Eigen::Vector3d::Zero();
  for (size_t i = 1; i < truth.size(); ++i) {
    const Eigen::Vector3d step = truth[i].translation - truth[i - 1].translation;
    walked += step.norm();
    const Eigen::AngleAxisd drift(yaw_rate * walked, Eigen::Vector3d::UnitY());
    if (o.velocity_bias_walk > 0)
      bias += o.velocity_bias_walk * std::sqrt(dt) * Eigen::Vector3d(n(rng), 0.3 * n(rng), n(rng));
    position += scale * (drift * step) + bias * dt +
                o.position_noise_m * Eigen::Vector3d(n(rng), 0.3 * n(rng), n(rng));
    for (const size_t j : jump_at) {
      if (j != i) continue;
      const double a = 2 * M_PI * u(rng);
      const double size = o.jump_min_m + (o.jump_max_m - o.jump_min_m) * u(rng);
      position += size * Eigen::Vector3d(std::cos(a), 0.3 * (u(rng) - 0.5), std::sin(a));
    }
    out.emplace_back(Eigen::Quaterniond(drift) * truth[i].rotation, position);
  }
  return out;
}

std::vector<ImuSample> SimulateImu(const std::vector<Rigid3d>& poses, double fps) {
  std::vector<ImuSample> samples;
  const double dt = 1.0 / fps;
  const Eigen::Vector3d gravity_up(0, 9.80665, 0);  // specific force at rest points up
  for (size_t i = 0; i < poses.size(); ++i) {
    const size_t a = i == 0 ? 0 : i - 1;
    const size_t b = std::min(poses.size() - 1, i + 1);
    ImuSample s;
    s.timestamp = i * dt;
    Eigen::Vector3d accel = Eigen::Vector3d::Zero();
    if (b > a && b - a == 2) {
      accel = (poses[b].translation - 2 * poses[i].translation + poses[a].translation) / (dt * dt);
    }
    const Eigen::Quaterniond camera_from_world = poses[i].rotation.conjugate();
    s.acceleration_g = camera_from_world * (accel + gravity_up) / 9.80665;
    if (b > i) {
      const Eigen::AngleAxisd delta(poses[i].rotation.conjugate() * poses[b].rotation);
      s.angular_velocity = delta.axis() * delta.angle() / dt;
    }
    samples.push_back(s);
  }
  return samples;
}

}  // namespace scenelabel

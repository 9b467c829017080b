#include "scenelabel/studio/view_camera.h"

#include <algorithm>
#include <cmath>

namespace scenelabel {

void ViewCamera::SetUp(const Eigen::Vector3d& up) {
  up_ = up.normalized();
  const Eigen::Vector3d seed =
      std::abs(up_.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitZ();
  ground_z_ = seed.cross(up_).normalized();
  ground_x_ = up_.cross(ground_z_).normalized();
}

Eigen::Vector3d ViewCamera::Forward() const {
  const Eigen::Vector3d offset =
      std::cos(pitch) * (std::sin(yaw) * ground_x_ + std::cos(yaw) * ground_z_) +
      std::sin(pitch) * up_;
  return -offset.normalized();
}

Eigen::Vector3d ViewCamera::Eye() const { return target - distance * Forward(); }

void ViewCamera::Basis(Eigen::Vector3d* right, Eigen::Vector3d* true_up,
                       Eigen::Vector3d* forward) const {
  *forward = Forward();
  Eigen::Vector3d r = forward->cross(up_);
  if (r.norm() < 1e-9)
    r = std::cos(yaw) * ground_x_ - std::sin(yaw) * ground_z_;  // looking along up
  *right = r.normalized();
  *true_up = right->cross(*forward).normalized();
}

Eigen::Matrix4f ViewCamera::ViewMatrix() const {
  Eigen::Vector3d r, u, f;
  Basis(&r, &u, &f);
  const Eigen::Vector3d eye = Eye();
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.block<1, 3>(0, 0) = r.transpose();
  m.block<1, 3>(1, 0) = u.transpose();
  m.block<1, 3>(2, 0) = -f.transpose();
  m(0, 3) = -r.dot(eye);
  m(1, 3) = -u.dot(eye);
  m(2, 3) = f.dot(eye);
  return m.cast<float>();
}

double ViewCamera::HalfHeightAtTarget() const { return distance * std::tan(fov_y / 2); }

Eigen::Matrix4f ViewCamera::ProjectionMatrix(double near_m, double far_m) const {
  const double aspect = static_cast<double>(width) / std::max(1, height);
  Eigen::Matrix4d p = Eigen::Matrix4d::Zero();
  if (orthographic) {
    const double t = HalfHeightAtTarget(), r = t * aspect;
    const double n = -far_m, f = far_m;  // symmetric depth range: nothing is clipped behind
    p(0, 0) = 1 / r;
    p(1, 1) = 1 / t;
    p(2, 2) = -2 / (f - n);
    p(2, 3) = -(f + n) / (f - n);
    p(3, 3) = 1;
  } else {
    const double t = 1 / std::tan(fov_y / 2);
    p(0, 0) = t / aspect;
    p(1, 1) = t;
    p(2, 2) = -(far_m + near_m) / (far_m - near_m);
    p(2, 3) = -2 * far_m * near_m / (far_m - near_m);
    p(3, 2) = -1;
  }
  return p.cast<float>();
}

void ViewCamera::Orbit(double dx, double dy) {
  yaw -= dx * 0.008;
  pitch = std::clamp(pitch + dy * 0.008, -1.55, 1.55);
}

void ViewCamera::Pan(double dx, double dy) {
  Eigen::Vector3d r, u, f;
  Basis(&r, &u, &f);
  const double metres_per_pixel = 2 * HalfHeightAtTarget() / std::max(1, height);
  target += (-dx * r + dy * u) * metres_per_pixel;
}

void ViewCamera::Zoom(double steps) {
  distance = std::clamp(distance * std::pow(0.88, steps), 0.05, 500.0);
}

void ViewCamera::FitTo(const Eigen::AlignedBox3d& bounds) {
  if (bounds.isEmpty()) return;
  target = bounds.center();
  const double radius = std::max(0.05, 0.5 * bounds.diagonal().norm());
  distance = radius / std::sin(fov_y / 2) * 1.05;
}

void ViewCamera::FaceFrom(const Eigen::Vector3d& point) {
  const Eigen::Vector3d offset = point - target;
  const double height = offset.dot(up_);
  const Eigen::Vector3d ground = offset - height * up_;
  if (ground.norm() < 1e-6) return;
  yaw = std::atan2(ground.dot(ground_x_), ground.dot(ground_z_));
  pitch = std::clamp(std::atan2(height, ground.norm()), 0.35, 1.1);
}

void ViewCamera::FitToScene(const Eigen::AlignedBox3d& bounds,
                            const std::vector<Rigid3d>& cameras) {
  FitTo(bounds);
  if (cameras.empty()) return;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const Rigid3d& c : cameras) mean += c.translation;
  FaceFrom(mean / static_cast<double>(cameras.size()));
}

void ViewCamera::SetStandardView(StandardView view) {
  orthographic = true;
  switch (view) {
    case StandardView::kTop:
      pitch = 1.5707;
      yaw = 0;
      break;
    case StandardView::kFront:
      pitch = 0;
      yaw = 0;
      break;
    case StandardView::kSide:
      pitch = 0;
      yaw = 1.5707963;
      break;
  }
}

ViewRay FrameRay(const PinholeCamera& camera, const Rigid3d& world_from_camera, double u,
                 double v) {
  ViewRay ray;
  ray.origin = world_from_camera.translation;
  ray.direction =
      (world_from_camera.rotation * camera.Unproject(Eigen::Vector2d(u, v), 1.0)).normalized();
  return ray;
}

ViewRay ViewCamera::PixelRay(double x, double y) const {
  Eigen::Vector3d r, u, f;
  Basis(&r, &u, &f);
  const double aspect = static_cast<double>(width) / std::max(1, height);
  const double nx = 2 * x / width - 1, ny = 1 - 2 * y / height;  // [-1, 1], y up
  ViewRay ray;
  if (orthographic) {
    const double t = HalfHeightAtTarget();
    ray.origin = Eye() - f * 50.0 + r * (nx * t * aspect) + u * (ny * t);
    ray.direction = f;
  } else {
    const double t = std::tan(fov_y / 2);
    ray.origin = Eye();
    ray.direction = (f + r * (nx * t * aspect) + u * (ny * t)).normalized();
  }
  return ray;
}

bool ViewCamera::ProjectToWindow(const Eigen::Vector3d& world, Eigen::Vector2d* pixel) const {
  const Eigen::Vector4f clip =
      ProjectionMatrix() * ViewMatrix() * Eigen::Vector4f(world.x(), world.y(), world.z(), 1.0f);
  if (clip.w() <= 1e-9f) return false;
  const double nx = clip.x() / clip.w(), ny = clip.y() / clip.w();
  *pixel = {(nx + 1) / 2 * width, (1 - ny) / 2 * height};
  return true;
}

}  // namespace scenelabel

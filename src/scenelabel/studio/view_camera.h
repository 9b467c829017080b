// The studio's viewing camera: orbit around a target, pan, zoom, fit to the scene, and top /
// front / side orthographic views; view and projection matrices for OpenGL, and the ray under a
// window pixel for picking. Pure math, tested without a window.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

#include "scenelabel/geometry/pinhole_camera.h"
#include "scenelabel/geometry/rigid3d.h"

namespace scenelabel {

struct ViewRay {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  Eigen::Vector3d direction = Eigen::Vector3d::UnitZ();  // unit
};

// The ray through pixel (u, v) of a capture frame (PinholeCamera's pixel convention) from its
// camera centre: a click in the studio's frame preview picks what it shows.
ViewRay FrameRay(const PinholeCamera& camera, const Rigid3d& world_from_camera, double u, double v);

enum class StandardView { kTop, kFront, kSide };

class ViewCamera {
 public:
  Eigen::Vector3d target = Eigen::Vector3d::Zero();
  double distance = 3.0;
  double yaw = 0.6;     // radians around `up`
  double pitch = 0.5;   // elevation above the horizontal plane, radians
  double fov_y = 0.87;  // radians (50 degrees)
  bool orthographic = false;
  int width = 1280, height = 800;  // viewport in pixels

  // The world's up (+y for gravity-aligned phone captures, -y for scenes in OpenCV camera axes).
  void SetUp(const Eigen::Vector3d& up);
  const Eigen::Vector3d& up() const { return up_; }

  Eigen::Vector3d Eye() const;
  Eigen::Vector3d Forward() const;  // unit, from eye to target
  Eigen::Matrix4f ViewMatrix() const;
  Eigen::Matrix4f ProjectionMatrix(double near_m = 0.01, double far_m = 100.0) const;

  // Mouse motion in pixels.
  void Orbit(double dx, double dy);
  void Pan(double dx, double dy);
  // Wheel steps (positive = closer).
  void Zoom(double steps);
  void FitTo(const Eigen::AlignedBox3d& bounds);
  // Turns the view about the target so that the eye is on the side of `point` and as high above
  // the ground as seen from the target (pitch clamped to 20-63 degrees): the studio opens from
  // where the capture's cameras were, the side of the objects the mesh has.
  void FaceFrom(const Eigen::Vector3d& point);
  // What the studio opens with and F does: FitTo, then FaceFrom the cameras' mean centre (none:
  // FitTo alone).
  void FitToScene(const Eigen::AlignedBox3d& bounds, const std::vector<Rigid3d>& cameras);
  void SetStandardView(StandardView view);

  // The ray through window pixel (x, y), origin top-left, pixel centres at +0.5.
  ViewRay PixelRay(double x, double y) const;
  // Window pixel of a world point (x right, y down); false when behind the camera.
  bool ProjectToWindow(const Eigen::Vector3d& world, Eigen::Vector2d* pixel) const;

 private:
  void Basis(Eigen::Vector3d* right, Eigen::Vector3d* true_up, Eigen::Vector3d* forward) const;
  double HalfHeightAtTarget() const;
  Eigen::Vector3d up_ = Eigen::Vector3d::UnitY();
  Eigen::Vector3d ground_x_ = Eigen::Vector3d::UnitX(), ground_z_ = Eigen::Vector3d::UnitZ();
};

}  // namespace scenelabel

// Per-frame labels from 3D annotations (the core of `scenelabel label`, issue 4; CLI to come):
// occlusion-aware instance masks from ray casting the whole scene mesh, visible and amodal 2D
// boxes, visible fraction and truncation, 3D boxes in the camera frame with projected corners,
// and keypoints with a visibility flag.
//
// Ownership rule: a pixel belongs to box k when the nearest scene surface along its ray lies
// inside box k (the hit point is tested, not its triangle, so a triangle straddling a box face
// is split exactly at the face). Where boxes overlap, the smallest box containing the point wins.
#pragma once

#include <Eigen/Core>
#include <array>
#include <memory>
#include <opencv2/core.hpp>
#include <vector>

#include "scenelabel/geometry/mesh.h"
#include "scenelabel/geometry/pinhole_camera.h"
#include "scenelabel/geometry/rigid3d.h"
#include "scenelabel/io/annotations.h"

namespace scenelabel {

// Pixel bounds, max exclusive; empty when x_max <= x_min.
struct PixelBox {
  int x_min = 0, y_min = 0, x_max = 0, y_max = 0;
  bool Empty() const { return x_max <= x_min || y_max <= y_min; }
  long long Area() const { return Empty() ? 0 : 1LL * (x_max - x_min) * (y_max - y_min); }
};

struct BoxLabel {
  int instance = 0;  // index in annotations.boxes
  int class_id = 0;
  long long visible_pixels = 0;
  long long amodal_pixels = 0;  // pixels of the in-box geometry with nothing else in front
  PixelBox visible_box;         // bounds of the visible mask
  PixelBox amodal_box;          // bounds of the in-box geometry's own mask (inside the image)
  double visible_fraction = 0.0;
  bool truncated = false;       // the in-box geometry reaches beyond the image
  Rigid3d camera_from_box;
  Eigen::Vector3d dimensions = Eigen::Vector3d::Zero();
  std::array<Eigen::Vector2d, 8> corners;  // projected OrientedBox::Corners() order
  std::array<double, 8> corner_depths{};   // z in the camera; <= 0 behind it
};

struct KeypointLabel {
  int index = 0;
  int class_id = 0;
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();
  double depth = 0.0;    // z in the camera, metres
  bool in_image = false;
  bool visible = false;  // in the image, in front of the camera and not hidden by the scene
};

struct FrameLabels {
  cv::Mat instance;              // CV_16UC1: k + 1 for box k, 0 = none
  std::vector<BoxLabel> boxes;   // boxes with at least one visible pixel, by instance
  std::vector<KeypointLabel> keypoints;
};

class FrameLabeler {
 public:
  // `scene`: the scene mesh (scene/integrated.ply) in world coordinates.
  FrameLabeler(const Mesh& scene, const Annotations& annotations);
  ~FrameLabeler();
  FrameLabeler(const FrameLabeler&) = delete;
  FrameLabeler& operator=(const FrameLabeler&) = delete;

  // Thread-safe; uses all cores.
  FrameLabels Label(const PinholeCamera& camera, const Rigid3d& world_from_camera) const;

  // Tolerance of the keypoint visibility test: a keypoint is hidden when the scene surface along
  // its ray is nearer than its depth by more than this (metres).
  double keypoint_tolerance_m = 0.02;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace scenelabel

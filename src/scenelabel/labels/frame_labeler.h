// Per-frame labels from 3D annotations (the core of `scenelabel label`): occlusion-aware instance
// masks from a z-buffer rendering of the whole scene mesh, visible and amodal 2D boxes, visible
// fraction and truncation, 3D boxes in the camera frame with projected corners, keypoints with a
// visibility flag from the depth buffer, and rectangles as projected corners.
//
// Ownership rule: every triangle of the label mesh has an owner, a box or none (LabelMesh). A
// pixel belongs to box k when the nearest surface there is a triangle owned by k AND the surface
// point at the pixel centre lies inside box k: a triangle straddling a box face is split exactly
// at the face. The plain owner of a triangle is the smallest box it meets (so where boxes overlap,
// the smallest wins); object_geometry.h refines that (support planes removed, objects re-fused
// finer).
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <map>
#include <memory>
#include <opencv2/core.hpp>
#include <vector>

#include "scenelabel/geometry/mesh.h"
#include "scenelabel/geometry/pinhole_camera.h"
#include "scenelabel/geometry/pixel_box.h"
#include "scenelabel/geometry/rigid3d.h"
#include "scenelabel/io/annotations.h"

namespace scenelabel {

struct BoxLabel {
  int instance = 0;  // index in annotations.boxes
  int class_id = 0;
  long long visible_pixels = 0;
  long long amodal_pixels = 0;  // pixels of the in-box geometry with nothing else in front
  PixelBox visible_box;         // bounds of the visible mask
  PixelBox amodal_box;          // bounds of the in-box geometry's own mask (inside the image)
  double visible_fraction = 0.0;
  bool truncated = false;  // the in-box geometry reaches beyond the image
  Rigid3d camera_from_box;
  Eigen::Vector3d dimensions = Eigen::Vector3d::Zero();
  std::array<Eigen::Vector2d, 8> corners;  // projected OrientedBox::Corners() order
  std::array<double, 8> corner_depths{};   // z in the camera; <= 0 behind it
};

struct KeypointLabel {
  int index = 0;
  int class_id = 0;
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();
  double depth = 0.0;  // z in the camera, metres
  bool in_image = false;
  bool visible = false;  // in the image, in front of the camera and not hidden by the scene
};

struct RectangleLabel {
  int index = 0;
  int class_id = 0;
  std::array<Eigen::Vector2d, 4> corners;  // (-w,-h), (+w,-h), (+w,+h), (-w,+h) half sizes
  bool in_front = false;                   // all four corners in front of the camera
};

struct FrameLabels {
  cv::Mat instance;             // CV_16UC1: k + 1 for box k, 0 = none
  cv::Mat depth;                // CV_32FC1 z of the rendered surface (0 = none), if asked for
  std::vector<BoxLabel> boxes;  // boxes with at least one visible pixel, by instance
  std::vector<KeypointLabel> keypoints;
  std::vector<RectangleLabel> rectangles;  // those with all corners in front of the camera
};

// Re-counts box's visible pixels, visible box and visible fraction from `instance` (value id)
// after a step moved its mask, all inside `window`; the amodal mask grows to hold the visible one.
void RecountVisible(const cv::Mat& instance, const cv::Rect& window, uint16_t id, BoxLabel* box);

// A box's visible box as an image rectangle.
cv::Rect VisibleRect(const BoxLabel& box);

// Where a step moved pixels of objects other than the one it worked on: per label (instance + 1),
// the image rectangle they changed in.
using ChangedRects = std::map<uint16_t, cv::Rect>;
void AddChanged(uint16_t label, const cv::Rect& rect, ChangedRects* changed);
// Re-counts each such object over that rectangle and its visible box (RecountVisible).
void RecountChanged(const ChangedRects& changed, FrameLabels* labels);

// The scene mesh with an owner per triangle: a box index, or -1 for background.
struct LabelMesh {
  Mesh mesh;
  std::vector<int32_t> owner;
};

// Plain ownership: a triangle belongs to the smallest box it meets (exact triangle-box test).
LabelMesh PlainLabelMesh(const Mesh& scene, const Annotations& annotations);

// The paper's rule, kept as the benchmarks' baseline: a triangle belongs to the smallest box that
// holds two of its three vertices. (Label with SetClipToBox(false): whole triangles, not cut at
// the box faces.)
LabelMesh PaperLabelMesh(const Mesh& scene, const Annotations& annotations);

class FrameLabeler {
 public:
  // `scene`: the scene mesh (scene/integrated.ply) in world coordinates; plain ownership.
  FrameLabeler(const Mesh& scene, const Annotations& annotations);
  FrameLabeler(LabelMesh mesh, const Annotations& annotations);
  ~FrameLabeler();
  FrameLabeler(const FrameLabeler&) = delete;
  FrameLabeler& operator=(const FrameLabeler&) = delete;

  // The frame's own depth, to clear labelled pixels where it is nearer than the rendered
  // surface by more than tolerance_m (an occluder the mesh lacks, or a bad pose).
  struct DepthCheck {
    cv::Mat depth_m;  // CV_32FC1 metres, 0 = invalid
    PinholeCamera camera;
    double tolerance_m = 0.05;
  };

  // Thread-safe, single-threaded: label frames in parallel.
  FrameLabels Label(const PinholeCamera& camera, const Rigid3d& world_from_camera,
                    const DepthCheck* depth_check = nullptr) const;

  const LabelMesh& label_mesh() const;

  // Whether a pixel of a box's triangle must also lie inside the box (default; triangles are cut
  // at the box faces). Off for the paper's rule and for surface ownership (object_geometry.h),
  // whose labels may reach beyond the box. Set before labelling.
  void SetClipToBox(bool clip);

  // Tolerance of the keypoint visibility test: a keypoint is hidden when the rendered surface at
  // its pixel is nearer than its depth by more than this (metres).
  double keypoint_tolerance_m = 0.02;
  // Fill FrameLabels::depth (costs a full-size float image per frame).
  bool output_depth = false;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace scenelabel

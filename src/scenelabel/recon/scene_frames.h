// Reads the frames of an imported scene for reconstruction: depth in metres (confidence-filtered,
// range-clipped, edges cleaned), colour at a reduced size, and the registration working frame.
#pragma once

#include <filesystem>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "scenelabel/geometry/pinhole_camera.h"
#include "scenelabel/io/camera_intrinsics.h"
#include "scenelabel/io/poses.h"
#include "scenelabel/io/scene_layout.h"
#include "scenelabel/recon/registration.h"

namespace scenelabel {

// Whether depth pixels on depth discontinuities (flying pixels, mixing the two surfaces) are
// dropped before fusion: kOn always (integrate's default: under pose error, background pixels
// beside a thin object's silhouette carve it out of the scene mesh), kAuto where no
// high-confidence map already did so (confidence/ applied at threshold 2 clears them, as ARKit
// marks them low; label's re-fusion default, where the kept edge pixels are the object's
// outline), kOff never. Registration drops them unless kOff (LoadWorking).
enum class EdgeFilter { kAuto, kOn, kOff };
EdgeFilter ParseEdgeFilter(const std::string& name);  // auto | on | off; throws OptionError
const char* EdgeFilterName(EdgeFilter filter);

struct FrameLoadOptions {
  int confidence_threshold = 2;  // zero depth where confidence < this (when confidence/ exists)
  double min_depth = 0.1;
  double max_depth = 3.0;
  EdgeFilter edge_filter = EdgeFilter::kOn;
  int max_working_width = 320;  // registration runs at depth size, halved until this wide

  void Validate() const;  // throws OptionError naming the field
};

class SceneFrames {
 public:
  // Checks that color/ (when the scene has colour), depth/ and frames.csv agree; throws
  // InputError naming the file otherwise.
  SceneFrames(const std::filesystem::path& scene, const FrameLoadOptions& options);

  int size() const { return static_cast<int>(records_.size()); }
  const std::vector<FrameRecord>& records() const { return records_; }
  const std::string& stem(int i) const { return stems_[i]; }
  const CaptureInfo& info() const { return info_; }
  const CameraIntrinsics& intrinsics() const { return intrinsics_; }
  const SceneLayout& layout() const { return layout_; }
  bool has_color() const { return has_color_; }
  bool has_confidence() const { return has_confidence_; }

  const PinholeCamera& depth_camera() const { return depth_camera_; }
  const PinholeCamera& working_camera() const { return working_camera_; }
  // The colour camera at 1/reduction size, as LoadColor(i, reduction) returns it.
  PinholeCamera ColorCamera(int reduction) const;
  // The largest reduction (1, 2, 4, 8) that keeps the colour at least `min_width` wide.
  int ColorReductionFor(int min_width) const;

  // CV_32FC1 metres at the depth camera's size, as fusion takes it (FrameLoadOptions::edge_filter);
  // thread-safe.
  cv::Mat LoadDepth(int i) const;
  // CV_8UC3 BGR at 1/reduction of the colour size; empty for depth-only scenes.
  cv::Mat LoadColor(int i, int reduction) const;
  // Depth (and grey for colour scenes) at the working size, for registration: depth edges are
  // dropped there unless the edge filter is off.
  RgbdFrame LoadWorking(int i, bool with_gray) const;
  RgbdFrame ToWorking(const cv::Mat& depth_m, const cv::Mat& color_bgr) const;

 private:
  SceneLayout layout_;
  FrameLoadOptions options_;
  CaptureInfo info_;
  CameraIntrinsics intrinsics_;
  std::vector<FrameRecord> records_;
  std::vector<std::string> stems_;
  bool has_color_ = false;
  bool has_confidence_ = false;
  PinholeCamera depth_camera_;
  PinholeCamera working_camera_;
};

// Zeroes depth pixels whose 3x3 neighbourhood spans more than `relative` * depth (flying pixels
// at occluding edges).
void FilterDepthEdges(cv::Mat* depth_m, double relative = 0.04);

}  // namespace scenelabel

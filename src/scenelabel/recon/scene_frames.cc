#include "scenelabel/recon/scene_frames.h"

#include <algorithm>
#include <opencv2/imgproc.hpp>

#include "scenelabel/io/image_io.h"
#include "scenelabel/io/scene_check.h"
#include "scenelabel/util/error.h"
#include "scenelabel/util/text.h"

namespace scenelabel {
namespace fs = std::filesystem;

void FilterDepthEdges(cv::Mat* depth_m, double relative) {
  SL_CHECK(depth_m && depth_m->type() == CV_32FC1);
  const cv::Mat src = depth_m->clone();
  for (int row = 0; row < src.rows; ++row) {
    float* out = depth_m->ptr<float>(row);
    for (int col = 0; col < src.cols; ++col) {
      const float z = src.ptr<float>(row)[col];
      if (!(z > 0)) continue;
      float lo = z, hi = z;
      for (int dr = -1; dr <= 1; ++dr) {
        const int r = row + dr;
        if (r < 0 || r >= src.rows) continue;
        const float* s = src.ptr<float>(r);
        for (int dc = -1; dc <= 1; ++dc) {
          const int c = col + dc;
          if (c < 0 || c >= src.cols || !(s[c] > 0)) continue;
          lo = std::min(lo, s[c]);
          hi = std::max(hi, s[c]);
        }
      }
      if (hi - lo > relative * z) out[col] = 0.0f;
    }
  }
}

EdgeFilter ParseEdgeFilter(const std::string& name) {
  if (name == "auto") return EdgeFilter::kAuto;
  if (name == "on") return EdgeFilter::kOn;
  if (name == "off") return EdgeFilter::kOff;
  throw OptionError("edge_filter", "auto, on or off");
}

const char* EdgeFilterName(EdgeFilter filter) {
  switch (filter) {
    case EdgeFilter::kOn:
      return "on";
    case EdgeFilter::kOff:
      return "off";
    case EdgeFilter::kAuto:
      break;
  }
  return "auto";
}

void FrameLoadOptions::Validate() const {
  if (confidence_threshold < 0 || confidence_threshold > 2)
    throw OptionError("confidence_threshold", "0, 1 or 2");
  if (!(min_depth >= 0)) throw OptionError("min_depth", "metres >= 0");
  if (!(max_depth > min_depth && max_depth <= 20))
    throw OptionError("max_depth", "metres in (min_depth, 20]");
  if (max_working_width < 16) throw OptionError("max_working_width", "pixels >= 16");
}

SceneFrames::SceneFrames(const fs::path& scene, const FrameLoadOptions& options)
    : layout_(scene), options_(options) {
  options.Validate();
  if (!fs::is_directory(scene))
    throw InputError(scene.string(), "", "expected a scene folder (run `scenelabel import`)");
  if (!fs::exists(layout_.Intrinsics()))
    throw InputError(layout_.Intrinsics().string(), "",
                     "file not found: the scene has no intrinsics");
  intrinsics_ = ReadCameraIntrinsics(layout_.Intrinsics());
  if (!fs::exists(layout_.FramesCsv()))
    throw InputError(layout_.FramesCsv().string(), "",
                     "file not found: the scene has no frames.csv");
  records_ = ReadFramesCsv(layout_.FramesCsv());
  if (records_.empty())
    throw InputError(layout_.FramesCsv().string(), "", "expected at least one frame");
  if (fs::exists(layout_.CaptureInfo())) info_ = ReadCaptureInfo(layout_.CaptureInfo());
  if (!fs::is_directory(layout_.DepthDir()))
    throw InputError(layout_.DepthDir().string(), "",
                     "expected a depth/ folder: integrate needs depth");
  for (const auto& r : records_) stems_.push_back(FrameStem(r.frame));
  CheckFolderMatchesFrames(layout_.DepthDir(), ".png", records_, layout_.FramesCsv());
  has_color_ = fs::is_directory(layout_.ColorDir()) && info_.has_color;
  if (has_color_)
    CheckFolderMatchesFrames(layout_.ColorDir(), ".jpg", records_, layout_.FramesCsv());
  has_confidence_ = options_.confidence_threshold > 0 && fs::is_directory(layout_.ConfidenceDir());
  depth_camera_ = intrinsics_.DepthCamera();
  // Probe the first depth image's size against the intrinsics.
  const cv::Size depth_size = ReadImageSize(layout_.DepthPath(stems_.front()));
  if (depth_size.width != depth_camera_.width || depth_size.height != depth_camera_.height) {
    throw InputError(
        layout_.DepthPath(stems_.front()).string(), "",
        "expected a " + std::to_string(depth_camera_.width) + "x" +
            std::to_string(depth_camera_.height) + " depth image (camera_intrinsics.json), got " +
            std::to_string(depth_size.width) + "x" + std::to_string(depth_size.height));
  }
  int w = depth_camera_.width, h = depth_camera_.height;
  while (w > options_.max_working_width && w % 2 == 0 && h % 2 == 0) {
    w /= 2;
    h /= 2;
  }
  working_camera_ = depth_camera_.Scaled(w, h);
}

PinholeCamera SceneFrames::ColorCamera(int reduction) const {
  const PinholeCamera& c = intrinsics_.color;
  return c.Scaled((c.width + reduction - 1) / reduction, (c.height + reduction - 1) / reduction);
}

int SceneFrames::ColorReductionFor(int min_width) const {
  int reduction = 1;
  while (reduction < 8 && intrinsics_.color.width / (reduction * 2) >= min_width) reduction *= 2;
  return reduction;
}

cv::Mat SceneFrames::LoadDepth(int i) const {
  const fs::path path = layout_.DepthPath(stems_[i]);
  const cv::Mat raw = ReadDepthPng(path, depth_camera_.width, depth_camera_.height);
  cv::Mat depth;
  raw.convertTo(depth, CV_32FC1, 1.0 / intrinsics_.depth_scale);
  bool confident = false;  // the sensor's high-confidence map cleared its unsure pixels
  if (has_confidence_) {
    const fs::path conf_path = layout_.ConfidencePath(stems_[i]);
    if (fs::exists(conf_path)) {
      const cv::Mat conf = ReadGrayPng(conf_path, depth.cols, depth.rows);
      depth.setTo(0.0f, conf < options_.confidence_threshold);
      confident = options_.confidence_threshold >= 2;
    }
  }
  const float lo = static_cast<float>(options_.min_depth),
              hi = static_cast<float>(options_.max_depth);
  for (int row = 0; row < depth.rows; ++row) {
    float* d = depth.ptr<float>(row);
    for (int col = 0; col < depth.cols; ++col)
      if (!(d[col] >= lo && d[col] <= hi)) d[col] = 0.0f;
  }
  if (options_.edge_filter == EdgeFilter::kOn ||
      (options_.edge_filter == EdgeFilter::kAuto && !confident))
    FilterDepthEdges(&depth);
  return depth;
}

cv::Mat SceneFrames::LoadColor(int i, int reduction) const {
  if (!has_color_) return {};
  return ReadColorImageReduced(layout_.ColorPath(stems_[i]), reduction, intrinsics_.color.width,
                               intrinsics_.color.height);
}

RgbdFrame SceneFrames::ToWorking(const cv::Mat& depth_m, const cv::Mat& color_bgr) const {
  RgbdFrame frame;
  frame.camera = working_camera_;
  // Registration drops depth edges even where fusion keeps them: an occluding edge is not a fixed
  // point of the surface (it moves with the viewpoint), which biases the alignment. Filtering
  // twice changes nothing, so depth LoadDepth filtered already comes through as it was.
  cv::Mat depth = depth_m;
  if (options_.edge_filter != EdgeFilter::kOff) {
    depth = depth_m.clone();
    FilterDepthEdges(&depth);
  }
  if (depth.cols == working_camera_.width) {
    frame.depth = depth;
  } else {
    cv::resize(depth, frame.depth, cv::Size(working_camera_.width, working_camera_.height), 0, 0,
               cv::INTER_NEAREST);
  }
  if (!color_bgr.empty()) {
    cv::Mat gray8, small;
    cv::cvtColor(color_bgr, gray8, cv::COLOR_BGR2GRAY);
    cv::resize(gray8, small, cv::Size(working_camera_.width, working_camera_.height), 0, 0,
               cv::INTER_AREA);
    small.convertTo(frame.gray, CV_32FC1, 1.0 / 255.0);
  }
  return frame;
}

RgbdFrame SceneFrames::LoadWorking(int i, bool with_gray) const {
  const cv::Mat depth = LoadDepth(i);
  cv::Mat color;
  if (with_gray && has_color_) color = LoadColor(i, ColorReductionFor(2 * working_camera_.width));
  return ToWorking(depth, color);
}

}  // namespace scenelabel

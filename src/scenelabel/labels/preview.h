// `scenelabel preview`: the labels drawn over the colour frames, for a quick quality check. Masks
// are tinted with the class colour, visible 2D boxes drawn as rectangles (amodal ones dashed
// when they differ), 3D boxes as wireframes through their projected corners, keypoints as dots
// (hollow when hidden), each object named with its class.
#pragma once

#include <filesystem>
#include <map>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "scenelabel/io/label_files.h"

namespace scenelabel {

// A distinct BGR colour per class id (the studio uses the same).
cv::Scalar ClassColor(int class_id);

struct PreviewFrame {
  cv::Mat bgr;       // the colour frame (black for depth-only scenes)
  cv::Mat instance;  // CV_16UC1 label image
  std::vector<Bbox2dRow> boxes;
  std::vector<Bbox3dRow> boxes_3d;
  std::vector<KeypointRow> keypoints;
};

// Draws in place over frame.bgr; `names` maps class id to name.
void DrawLabels(const std::map<int, std::string>& names, PreviewFrame* frame);

struct PreviewOptions {
  std::filesystem::path out;  // folder of PNGs, or a file ending in .mp4; default <scene>/preview
  std::vector<int> frames;    // frame indices; empty = all labelled
  int every = 1;
  double scale = 0.5;  // output size relative to the colour frames

  void Validate() const;  // throws OptionError naming the field
};

struct PreviewResult {
  int frames = 0;
  std::filesystem::path out;
};

PreviewResult PreviewScene(const std::filesystem::path& scene, const PreviewOptions& options);

}  // namespace scenelabel

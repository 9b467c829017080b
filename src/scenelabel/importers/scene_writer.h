// Shared by the importers: writes the files of one scene into a staging folder.
#pragma once

#include <filesystem>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "scenelabel/io/camera_intrinsics.h"
#include "scenelabel/io/poses.h"
#include "scenelabel/io/scene_layout.h"
#include "scenelabel/util/fs.h"

namespace scenelabel {

struct ImportOptions;

class SceneWriter {
 public:
  // Creates the staging folder for dataset/name (throws if it exists and !overwrite).
  SceneWriter(const std::filesystem::path& target, bool overwrite, bool has_color,
              bool has_confidence);

  const SceneLayout& layout() const { return layout_; }
  const std::filesystem::path& target() const { return staged_.target(); }

  // Thread-safe per frame: each call writes its own file.
  void WriteColor(int frame, const cv::Mat& bgr, int jpeg_quality) const;
  void WriteDepth(int frame, const cv::Mat& depth_mm) const;
  void WriteConfidence(int frame, const cv::Mat& confidence) const;

  // Copies what a capture may carry beside its raw data (synth writes these): annotations.json
  // (validated) into the scene, and ground_truth/ with its per-frame files and frames.csv rows
  // limited to the kept frames.
  void CopyCaptureExtras(const std::filesystem::path& capture,
                         const std::vector<FrameRecord>& kept);

  // When the scene being replaced has an annotations.json (the user's boxes), it and its .bak go
  // into the new scene instead of the capture's, in the same atomic swap.
  void KeepExistingAnnotations() { keep_annotations_ = true; }

  // Writes frames.csv, camera_intrinsics.json, capture.json and (when given) ground truth poses,
  // then renames the staging folder into place.
  void Finish(const std::vector<FrameRecord>& frames, const CameraIntrinsics& intrinsics,
              const CaptureInfo& info, const std::optional<std::vector<FrameRecord>>& ground_truth);

 private:
  StagedDir staged_;
  std::filesystem::path metadata_source_;
  SceneLayout layout_;
  bool keep_annotations_ = false;
};

// Identity poses for the same frames and timestamps (an import with --no-poses).
std::vector<FrameRecord> WithoutPoses(std::vector<FrameRecord> frames);

// Intrinsics from --intrinsics FILE for images of width x height: camera_intrinsics.json or
// Open3D JSON (scaled when its size differs), {"fx","fy","cx","cy"} JSON, camera_matrix.csv, or
// a whitespace 3x3 matrix.
PinholeCamera ReadIntrinsicsFile(const std::filesystem::path& path, int width, int height);

}  // namespace scenelabel

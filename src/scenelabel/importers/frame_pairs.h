// Shared by the importers of formats that store one colour and one depth image per frame
// (TUM, 7-Scenes, Open3D/Redwood): validates and writes the scene in parallel.
#pragma once

#include <filesystem>
#include <functional>
#include <optional>
#include <vector>

#include "scenelabel/geometry/pinhole_camera.h"
#include "scenelabel/importers/importer.h"
#include "scenelabel/io/poses.h"
#include "scenelabel/io/scene_layout.h"

namespace scenelabel {

struct FramePair {
  FrameRecord record;           // frame index (file stem), timestamp, pose (if any)
  std::filesystem::path color;  // empty for depth-only
  std::filesystem::path depth;
};

struct FramePairImport {
  std::vector<FramePair> frames;  // all frames of the capture, before --every
  PinholeCamera color_camera;     // for the colour images as they are on disk
  PinholeCamera depth_camera;     // for the depth images as they are on disk
  double depth_to_mm = 1.0;       // stored value * depth_to_mm = millimetres
  uint16_t invalid_depth = 0;     // a value that means "no reading" besides 0 (65535 in 7-Scenes)
  double fps = 30.0;
  bool poses_are_ground_truth = false;
  bool has_poses = true;
  CaptureInfo info;  // source_format and source_path filled by the caller
  // Writes what else the scene gets (ground truth) into the staged scene, before it is renamed
  // into place; may be empty.
  std::function<void(const SceneLayout& staged)> write_extras;
};

ImportResult WriteFramePairs(const FramePairImport& input, const std::filesystem::path& target,
                             const ImportOptions& options);

}  // namespace scenelabel

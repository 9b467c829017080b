// Validation of a scene folder: `scenelabel check` and the first step of every later stage.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "scenelabel/io/camera_intrinsics.h"
#include "scenelabel/io/poses.h"

namespace scenelabel {

struct SceneSummary {
  std::filesystem::path root;
  int num_frames = 0;
  bool has_color = false;
  bool has_confidence = false;
  int color_width = 0, color_height = 0;
  int depth_width = 0, depth_height = 0;
  bool has_trajectory = false;
  bool has_mesh = false;
  bool has_annotations = false;
  int num_boxes = 0;
  double path_length_m = 0.0;  // along frames.csv poses
  double duration_s = 0.0;
  std::string pose_source;  // from capture.json, "unknown" without it
  std::vector<std::string> warnings;
};

struct SceneCheckOptions {
  bool decode_depth = true;  // decode every depth PNG (catches corrupt files); else headers only
};

// One file `<frame stem><extension>` in `dir` per row of frames.csv and no others; throws
// InputError naming `dir` and the first missing or extra files.
void CheckFolderMatchesFrames(const std::filesystem::path& dir, const std::string& extension,
                              const std::vector<FrameRecord>& frames,
                              const std::filesystem::path& frames_csv);

// Checks that frames.csv, camera_intrinsics.json and the image folders agree: one colour and one
// depth file per frames.csv row and no others, image sizes equal to the intrinsics, poses finite
// with unit quaternions, trajectory.log (when present) one pose per frame, annotations parse.
// Throws InputError naming the first file that is wrong.
SceneSummary CheckScene(const std::filesystem::path& scene, const SceneCheckOptions& options = {});

}  // namespace scenelabel

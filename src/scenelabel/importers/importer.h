// `scenelabel import`: turns a raw capture (Stray Scanner, TUM RGB-D, Open3D/Redwood folder,
// 7-Scenes/3DMatch folder, one SUN RGB-D frame) into a scene folder (FORMATS.md §2). The scene is
// built beside its target and renamed into place, so a failed import leaves nothing behind.
#pragma once

#include <filesystem>
#include <string>

namespace scenelabel {

struct ImportOptions {
  // "auto" (detect from the files), "stray", "tum", "redwood", "7scenes" or "sunrgbd".
  std::string format = "auto";
  // SUN RGB-D: the frame (file stem) to import; each frame is a scene of its own. Empty: the
  // folder's only frame. The scene is named <folder>-<frame> when it is given.
  std::string frame;
  // Keep every N-th frame (N >= 1). Kept frames keep their capture frame index as file stem.
  int every = 1;
  // Stray: zero depth where confidence < this (0, 1 or 2; default 2 as Stray's importer).
  int confidence = 2;
  // Resize the colour images to width x height (0 = keep); intrinsics are scaled to match.
  int width = 0;
  int height = 0;
  // Intrinsics file overriding the capture's: camera_intrinsics.json / Open3D JSON, a
  // camera_matrix.csv or a 3x3 text matrix.
  std::filesystem::path intrinsics;
  // TUM intrinsics preset "fr1", "fr2" or "fr3"; empty = from the folder name, else --intrinsics.
  std::string tum_preset;
  // Drop the capture's poses: frames.csv gets identity poses and pose_source "none"; poses that are
  // ground truth are still kept under ground_truth/.
  bool no_poses = false;
  // Replace an existing scene folder instead of skipping it.
  bool force = false;
  // With force: keep the replaced scene's annotations.json instead of the capture's.
  bool keep_annotations = false;
  int jpeg_quality = 90;
  // Name of the scene folder in the dataset; empty = the capture folder's name.
  std::string scene_name;
  // Stray odometry.csv before app 1.2 has no timestamps: rows are 1/fps apart.
  double fps = 60.0;

  // Throws InputError naming the option when a value is out of range.
  void Validate() const;  // throws OptionError naming the field
};

struct ImportResult {
  std::filesystem::path scene;
  std::string format;
  int num_frames = 0;
  bool has_color = false;
  bool skipped = false;  // the scene existed and --force was not given
  double seconds = 0.0;
};

// Detects the capture's format from its files; throws InputError when none matches.
std::string DetectCaptureFormat(const std::filesystem::path& capture);

// Imports one capture into dataset/<scene name>.
ImportResult ImportCapture(const std::filesystem::path& capture,
                           const std::filesystem::path& dataset, const ImportOptions& options);

}  // namespace scenelabel

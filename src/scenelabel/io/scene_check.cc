#include "scenelabel/io/scene_check.h"

#include <set>

#include "scenelabel/io/annotations.h"
#include "scenelabel/io/image_io.h"
#include "scenelabel/io/scene_layout.h"
#include "scenelabel/util/error.h"
#include "scenelabel/util/text.h"

namespace scenelabel {
namespace fs = std::filesystem;
namespace {

std::set<std::string> StemsWithExtension(const fs::path& dir, const std::string& extension) {
  std::set<std::string> stems;
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (entry.is_regular_file() && entry.path().extension() == extension) {
      stems.insert(entry.path().stem().string());
    }
  }
  return stems;
}

std::string FirstFew(const std::vector<std::string>& items) {
  std::string out;
  for (size_t i = 0; i < items.size() && i < 5; ++i) out += (i ? ", " : "") + items[i];
  if (items.size() > 5) out += ", ... (" + std::to_string(items.size()) + " in all)";
  return out;
}

// Every frame has a file in `dir` and there are no others.
}  // namespace

void CheckFolderMatchesFrames(const fs::path& dir, const std::string& extension,
                              const std::vector<FrameRecord>& frames, const fs::path& frames_csv) {
  if (!fs::is_directory(dir)) throw InputError(dir.string(), "", "folder not found");
  std::set<std::string> stems = StemsWithExtension(dir, extension);
  std::vector<std::string> missing;
  for (const FrameRecord& f : frames) {
    const std::string stem = FrameStem(f.frame);
    if (stems.erase(stem) == 0) missing.push_back(stem + extension);
  }
  if (!missing.empty()) {
    throw InputError(dir.string(), "",
                     "expected a file for every row of " + frames_csv.string() + ", missing " +
                         FirstFew(missing));
  }
  if (!stems.empty()) {
    const std::vector<std::string> extra(stems.begin(), stems.end());
    throw InputError(
        dir.string(), "",
        "expected only files listed in " + frames_csv.string() + ", got extra " + FirstFew(extra));
  }
}

SceneSummary CheckScene(const fs::path& scene, const SceneCheckOptions& options) {
  if (!fs::is_directory(scene)) throw InputError(scene.string(), "", "scene folder not found");
  const SceneLayout layout(scene);
  SceneSummary summary;
  summary.root = scene;
  const CameraIntrinsics intrinsics = ReadCameraIntrinsics(layout.Intrinsics());
  const std::vector<FrameRecord> frames = ReadFramesCsv(layout.FramesCsv());
  if (frames.empty())
    throw InputError(layout.FramesCsv().string(), "", "expected at least one frame");
  summary.num_frames = static_cast<int>(frames.size());
  summary.duration_s = frames.back().timestamp - frames.front().timestamp;
  for (size_t i = 1; i < frames.size(); ++i) {
    summary.path_length_m +=
        (frames[i].world_from_camera.translation - frames[i - 1].world_from_camera.translation)
            .norm();
  }
  summary.pose_source = "unknown";
  if (fs::exists(layout.CaptureInfo())) {
    const CaptureInfo info = ReadCaptureInfo(layout.CaptureInfo());
    summary.pose_source = PoseSourceName(info.pose_source);
    summary.has_color = info.has_color;
  } else {
    summary.has_color = fs::is_directory(layout.ColorDir());
  }

  if (summary.has_color) {
    CheckFolderMatchesFrames(layout.ColorDir(), ".jpg", frames, layout.FramesCsv());
    for (const FrameRecord& f : frames) {
      const fs::path path = layout.ColorPath(FrameStem(f.frame));
      const cv::Size size = ReadImageSize(path);
      if (size.width != intrinsics.color.width || size.height != intrinsics.color.height) {
        throw InputError(path.string(), "",
                         "expected " + std::to_string(intrinsics.color.width) + "x" +
                             std::to_string(intrinsics.color.height) + " as in " +
                             layout.Intrinsics().string() + ", got " + std::to_string(size.width) +
                             "x" + std::to_string(size.height));
      }
    }
    summary.color_width = intrinsics.color.width;
    summary.color_height = intrinsics.color.height;
  }

  CheckFolderMatchesFrames(layout.DepthDir(), ".png", frames, layout.FramesCsv());
  const PinholeCamera depth_camera = intrinsics.DepthCamera();
  for (const FrameRecord& f : frames) {
    const fs::path path = layout.DepthPath(FrameStem(f.frame));
    if (options.decode_depth) {
      ReadDepthPng(path, depth_camera.width, depth_camera.height);
    } else {
      const cv::Size size = ReadImageSize(path);
      if (size.width != depth_camera.width || size.height != depth_camera.height) {
        throw InputError(path.string(), "",
                         "expected " + std::to_string(depth_camera.width) + "x" +
                             std::to_string(depth_camera.height) + ", got " +
                             std::to_string(size.width) + "x" + std::to_string(size.height));
      }
    }
  }
  summary.depth_width = depth_camera.width;
  summary.depth_height = depth_camera.height;

  if (fs::is_directory(layout.ConfidenceDir())) {
    CheckFolderMatchesFrames(layout.ConfidenceDir(), ".png", frames, layout.FramesCsv());
    summary.has_confidence = true;
  }
  if (fs::exists(layout.TrajectoryLog())) {
    const std::vector<Rigid3d> poses = ReadTrajectoryLog(layout.TrajectoryLog());
    if (poses.size() != frames.size()) {
      throw InputError(layout.TrajectoryLog().string(), "",
                       "expected one pose per frame (" + std::to_string(frames.size()) + "), got " +
                           std::to_string(poses.size()));
    }
    summary.has_trajectory = true;
  }
  summary.has_mesh = fs::exists(layout.IntegratedMesh());
  if (fs::exists(layout.Annotations())) {
    summary.num_boxes = static_cast<int>(ReadAnnotations(layout.Annotations()).boxes.size());
    summary.has_annotations = true;
  }
  return summary;
}

}  // namespace scenelabel

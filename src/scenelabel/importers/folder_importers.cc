// 7-Scenes / 3DMatch folders (frame-NNNNNN.{color.jpg,depth.png,pose.txt}) and Open3D / Redwood
// folders (color/ or image/, depth/, trajectory.log or odometry.log, intrinsics JSON).
#include <algorithm>
#include <regex>

#include "scenelabel/importers/frame_pairs.h"
#include "scenelabel/importers/importers_internal.h"
#include "scenelabel/importers/scene_writer.h"
#include "scenelabel/io/image_io.h"
#include "scenelabel/util/error.h"
#include "scenelabel/util/log.h"
#include "scenelabel/util/text.h"

namespace scenelabel {
namespace fs = std::filesystem;
namespace {

std::vector<fs::path> SortedFiles(const fs::path& dir, const std::vector<std::string>& extensions) {
  std::vector<fs::path> files;
  for (const auto& entry : fs::directory_iterator(dir)) {
    const std::string ext = entry.path().extension().string();
    if (entry.is_regular_file() &&
        std::find(extensions.begin(), extensions.end(), ext) != extensions.end()) {
      files.push_back(entry.path());
    }
  }
  std::sort(files.begin(), files.end());
  return files;
}

PinholeCamera DefaultPrimeSense(int width, int height) {
  PinholeCamera c;
  c.width = 640;
  c.height = 480;
  c.fx = c.fy = 525.0;
  c.cx = 319.5;
  c.cy = 239.5;
  return c.Scaled(width, height);
}

Rigid3d ReadPoseTxt(const fs::path& path) {
  std::vector<double> values;
  for (const std::string& f : SplitWhitespace(ReadTextFile(path))) {
    const auto v = ParseDouble(f);
    if (!v)
      throw InputError(path.string(), "", "expected a 4x4 matrix of numbers, got '" + f + "'");
    values.push_back(*v);
  }
  if (values.size() != 16) {
    throw InputError(path.string(), "",
                     "expected a 4x4 matrix (16 numbers), got " + std::to_string(values.size()));
  }
  return ParsePoseMatrix(values, path.string(), "");
}

}  // namespace

bool LooksLikeSevenScenes(const fs::path& capture) {
  for (const auto& entry : fs::directory_iterator(capture)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind("frame-", 0) == 0 && name.find(".depth.png") != std::string::npos) return true;
  }
  return false;
}

ImportResult ImportSevenScenes(const fs::path& capture, const fs::path& target,
                               const ImportOptions& options) {
  const std::regex pattern(R"(frame-(\d+)\.depth\.png)");
  std::vector<int> indices;
  for (const auto& entry : fs::directory_iterator(capture)) {
    std::smatch match;
    const std::string name = entry.path().filename().string();
    if (std::regex_match(name, match, pattern)) indices.push_back(std::stoi(match[1]));
  }
  std::sort(indices.begin(), indices.end());
  FramePairImport input;
  input.info.source_format = "7scenes";
  // Kinect v1 depth and colour of 7-Scenes are not registered: integrate registers by geometry.
  input.info.extra["depth_color_registered"] = false;
  input.info.source_path = fs::absolute(capture).string();
  input.invalid_depth = 65535;
  input.fps = 30.0;
  input.poses_are_ground_truth = true;
  auto name = [&](int i, const char* suffix) {
    char buffer[64];
    std::snprintf(buffer, sizeof(buffer), "frame-%06d.%s", i, suffix);
    return capture / buffer;
  };
  input.has_poses = fs::exists(name(indices.front(), "pose.txt"));
  const bool has_color = fs::exists(name(indices.front(), "color.jpg")) ||
                         fs::exists(name(indices.front(), "color.png"));
  for (int i : indices) {
    FramePair pair;
    pair.record.frame = i;
    pair.record.timestamp = i / input.fps;
    pair.depth = name(i, "depth.png");
    if (has_color) {
      pair.color = fs::exists(name(i, "color.jpg")) ? name(i, "color.jpg") : name(i, "color.png");
    }
    if (input.has_poses) pair.record.world_from_camera = ReadPoseTxt(name(i, "pose.txt"));
    input.frames.push_back(pair);
  }
  const cv::Size depth_size = ReadImageSize(input.frames.front().depth);
  const cv::Size color_size = has_color ? ReadImageSize(input.frames.front().color) : depth_size;
  if (!options.intrinsics.empty()) {
    input.color_camera =
        ReadIntrinsicsFile(options.intrinsics, color_size.width, color_size.height);
  } else if (fs::exists(capture / "camera-intrinsics.txt")) {
    input.color_camera =
        ReadIntrinsicsFile(capture / "camera-intrinsics.txt", color_size.width, color_size.height);
  } else {
    // 7-Scenes' published intrinsics.
    PinholeCamera c;
    c.width = color_size.width;
    c.height = color_size.height;
    c.fx = c.fy = 585.0;
    c.cx = 320.0;
    c.cy = 240.0;
    input.color_camera = c;
    LogWarning(capture.string() + ": no camera-intrinsics.txt, using 7-Scenes' fx=fy=585");
  }
  input.depth_camera = input.color_camera.Scaled(depth_size.width, depth_size.height);
  LogInfo(capture.string() +
          ": 7-Scenes depth is not registered to colour; the depth camera's "
          "intrinsics are used for both");
  return WriteFramePairs(input, target, options);
}

bool LooksLikeRedwood(const fs::path& capture) {
  return (fs::is_directory(capture / "color") || fs::is_directory(capture / "image")) &&
         fs::is_directory(capture / "depth");
}

ImportResult ImportRedwood(const fs::path& capture, const fs::path& target,
                           const ImportOptions& options) {
  const fs::path color_dir =
      fs::is_directory(capture / "color") ? capture / "color" : capture / "image";
  const std::vector<fs::path> colors = SortedFiles(color_dir, {".jpg", ".png"});
  const std::vector<fs::path> depths = SortedFiles(capture / "depth", {".png"});
  if (colors.size() != depths.size()) {
    throw InputError((capture / "depth").string(), "",
                     "expected one depth image per colour image in " + color_dir.string() + " (" +
                         std::to_string(colors.size()) + "), got " + std::to_string(depths.size()));
  }
  if (colors.empty()) throw InputError(color_dir.string(), "", "expected images, found none");

  FramePairImport input;
  input.info.source_format = "redwood";
  input.info.source_path = fs::absolute(capture).string();
  input.fps = 30.0;
  std::vector<Rigid3d> poses;
  for (const fs::path& candidate :
       {capture / "trajectory.log", capture / "scene" / "trajectory.log",
        capture / "test_scene" / "trajectory.log", capture / "odometry.log"}) {
    if (fs::exists(candidate)) {
      poses = ReadTrajectoryLog(candidate);
      if (poses.size() != colors.size()) {
        throw InputError(candidate.string(), "",
                         "expected one pose per image (" + std::to_string(colors.size()) +
                             "), got " + std::to_string(poses.size()));
      }
      input.info.extra["pose_file"] = candidate.lexically_relative(capture).string();
      break;
    }
  }
  input.has_poses = !poses.empty();
  for (size_t i = 0; i < colors.size(); ++i) {
    FramePair pair;
    pair.record.frame = static_cast<int>(i);
    pair.record.timestamp = i / input.fps;
    pair.color = colors[i];
    pair.depth = depths[i];
    if (input.has_poses) pair.record.world_from_camera = poses[i];
    input.frames.push_back(pair);
  }
  const cv::Size size = ReadImageSize(colors.front());
  fs::path intrinsics_file = options.intrinsics;
  if (intrinsics_file.empty()) {
    for (const auto& entry : fs::directory_iterator(capture)) {
      if (entry.path().extension() == ".json" && entry.is_regular_file()) {
        intrinsics_file = entry.path();
        break;
      }
    }
  }
  if (!intrinsics_file.empty()) {
    input.color_camera = ReadIntrinsicsFile(intrinsics_file, size.width, size.height);
  } else {
    input.color_camera = DefaultPrimeSense(size.width, size.height);
    LogWarning(capture.string() +
               ": no intrinsics JSON found, using PrimeSense defaults "
               "(fx=fy=525, cx=319.5, cy=239.5)");
  }
  const cv::Size depth_size = ReadImageSize(depths.front());
  input.depth_camera = input.color_camera.Scaled(depth_size.width, depth_size.height);
  return WriteFramePairs(input, target, options);
}

}  // namespace scenelabel

// SUN RGB-D frames in the layout of its 3D detection exports (mmdetection3d's sunrgbd_trainval):
// image/<stem>.jpg, depth PNGs in millimetres (depth_derived/ or depth/; the .mat point clouds
// are not read), calib/<stem>.txt (Rtilt, then K, each nine numbers column-major) and
// label/<stem>.txt (one hand-made box per line). Every frame is a view of its own, so one import
// makes one single-frame scene: the camera is the world (OpenCV axes, identity pose), the boxes
// go to ground_truth/boxes.json in that frame and the true up (Rtilt's) to ground_truth/up.json.

#include <algorithm>
#include <nlohmann/json.hpp>

#include "scenelabel/importers/frame_pairs.h"
#include "scenelabel/importers/importers_internal.h"
#include "scenelabel/io/annotations.h"
#include "scenelabel/io/image_io.h"
#include "scenelabel/io/json_util.h"
#include "scenelabel/io/sunrgbd_files.h"
#include "scenelabel/util/error.h"
#include "scenelabel/util/fs.h"
#include "scenelabel/util/text.h"

namespace scenelabel {
namespace fs = std::filesystem;
namespace {

// The camera's OpenCV axes from upright depth coordinates: depth = (x, z, -y) of the camera.
Eigen::Matrix3d CameraFromUpright(const Eigen::Matrix3d& tilt) {
  Eigen::Matrix3d depth_from_camera;
  depth_from_camera << 1, 0, 0, 0, 0, 1, 0, -1, 0;
  return depth_from_camera.transpose() * tilt.transpose();
}

struct SunRgbdBoxes {
  Annotations boxes;
  std::vector<std::string> class_names;
};

// label/<stem>.txt in the camera's frame; a box's local y is up (its height), x its length.
SunRgbdBoxes ReadSunRgbdBoxes(const fs::path& path, const Eigen::Matrix3d& camera_from_upright) {
  SunRgbdBoxes out;
  for (const SunRgbdLabel& label : ReadSunRgbdLabels(path)) {
    const Eigen::Vector3d x(label.heading.x(), label.heading.y(), 0);
    const Eigen::Vector3d up(0, 0, 1);
    Eigen::Matrix3d upright_from_box;  // columns: length, height, length x height (the width)
    upright_from_box << x, up, x.cross(up);
    BoxAnnotation box;
    const auto known = std::find(out.class_names.begin(), out.class_names.end(), label.class_name);
    box.class_id = static_cast<int>(known - out.class_names.begin());
    if (known == out.class_names.end()) out.class_names.push_back(label.class_name);
    box.box.center = camera_from_upright * label.centroid;
    box.box.rotation = Eigen::Quaterniond(camera_from_upright * upright_from_box).normalized();
    const Eigen::Vector3d& half = label.half_width_length_height;
    box.box.dimensions = 2 * Eigen::Vector3d(half.y(), half.z(), half.x());
    out.boxes.boxes.push_back(box);
  }
  out.boxes.extra["class_names"] = out.class_names;
  return out;
}

std::vector<std::string> FrameStems(const fs::path& capture) {
  std::vector<std::string> stems;
  for (const auto& entry : fs::directory_iterator(capture / "calib"))
    if (entry.path().extension() == ".txt") stems.push_back(entry.path().stem().string());
  std::sort(stems.begin(), stems.end());
  return stems;
}

std::string ChooseFrame(const fs::path& capture, const ImportOptions& options) {
  const std::vector<std::string> stems = FrameStems(capture);
  if (!options.frame.empty()) {
    if (std::find(stems.begin(), stems.end(), options.frame) == stems.end())
      throw InputError((capture / "calib").string(), "",
                       "expected a calib/" + options.frame + ".txt for --frame " + options.frame);
    return options.frame;
  }
  if (stems.size() == 1) return stems.front();
  std::string list;
  for (size_t i = 0; i < stems.size() && i < 5; ++i) list += (i ? ", " : "") + stems[i];
  if (stems.size() > 5) list += ", ...";
  throw InputError(capture.string(), "",
                   "expected --frame with one of its " + std::to_string(stems.size()) +
                       " SUN RGB-D frames (" + list + "): each frame is a scene of its own");
}

fs::path DepthPng(const fs::path& capture, const std::string& stem) {
  for (const fs::path& p :
       {capture / "depth_derived" / (stem + ".png"), capture / "depth" / (stem + ".png")})
    if (fs::exists(p)) return p;
  throw InputError((capture / "depth_derived" / (stem + ".png")).string(), "",
                   "expected a depth PNG in millimetres there or in depth/ (the .mat point "
                   "clouds are not read)");
}

}  // namespace

bool LooksLikeSunRgbd(const fs::path& capture) {
  return fs::is_directory(capture / "calib") && fs::is_directory(capture / "image") &&
         (fs::is_directory(capture / "depth_derived") || fs::is_directory(capture / "depth"));
}

ImportResult ImportSunRgbd(const fs::path& capture, const fs::path& target,
                           const ImportOptions& options) {
  const std::string stem = ChooseFrame(capture, options);
  const auto index = ParseInt(stem);
  if (!index || *index < 0 || *index > 99999999)
    throw InputError((capture / "calib" / (stem + ".txt")).string(), "",
                     "expected a numeric frame name");
  FramePair pair;
  pair.record.frame = static_cast<int>(*index);
  pair.color = capture / "image" / (stem + ".jpg");
  if (!fs::exists(pair.color)) throw InputError(pair.color.string(), "", "file not found");
  pair.depth = DepthPng(capture, stem);
  const SunRgbdCalib calib = ReadSunRgbdCalib(capture / "calib" / (stem + ".txt"));
  FramePairImport input;
  input.info.source_format = "sunrgbd";
  input.info.source_path = fs::absolute(capture).string();
  input.info.extra["frame"] = stem;
  input.has_poses = true;  // one view: its camera is the world, exactly
  input.poses_are_ground_truth = true;
  input.frames.push_back(pair);
  const cv::Size color_size = ReadImageSize(pair.color), depth_size = ReadImageSize(pair.depth);
  input.color_camera = calib.camera;
  input.color_camera.width = color_size.width;
  input.color_camera.height = color_size.height;
  input.depth_camera = input.color_camera.Scaled(depth_size.width, depth_size.height);
  const Eigen::Matrix3d camera_from_upright = CameraFromUpright(calib.tilt);
  const fs::path labels = capture / "label" / (stem + ".txt");
  input.write_extras = [&](const SceneLayout& scene) {
    CreateDirectories(scene.GroundTruthDir());
    const Eigen::Vector3d up = camera_from_upright * Eigen::Vector3d::UnitZ();
    WriteJsonFile(scene.GroundTruthDir() / "up.json",
                  {{"up", {up.x(), up.y(), up.z()}}, {"source", "Rtilt"}});
    if (fs::exists(labels))
      WriteAnnotations(scene.GroundTruth().Boxes(),
                       ReadSunRgbdBoxes(labels, camera_from_upright).boxes);
  };
  return WriteFramePairs(input, target, options);
}

}  // namespace scenelabel

// SUN RGB-D frames in the layout of its 3D detection exports (mmdetection3d's sunrgbd_trainval):
// image/<stem>.jpg, depth PNGs in millimetres (depth_derived/ or depth/; the .mat point clouds
// are not read), calib/<stem>.txt (Rtilt, then K, each nine numbers column-major) and
// label/<stem>.txt (one hand-made box per line). Every frame is a view of its own, so one import
// makes one single-frame scene: the camera is the world (OpenCV axes, identity pose), the boxes
// go to ground_truth/boxes.json in that frame and the true up (Rtilt's) to ground_truth/up.json.
//
// The labels' facts, as the dataset defines them: a line is the class name, the 2D box (x, y,
// width, height in pixels), the centroid in upright depth coordinates (x right, y forward, z up:
// Rtilt times the depth coordinates, which are the camera's x, z, -y), the half sizes along the
// box's own width (y), length (x) and height (z) axes, and the direction (cos, sin) of the box's
// x axis in the ground plane.
#include <cmath>
#include <nlohmann/json.hpp>

#include "scenelabel/geometry/rigid3d.h"
#include "scenelabel/importers/frame_pairs.h"
#include "scenelabel/importers/importers_internal.h"
#include "scenelabel/io/annotations.h"
#include "scenelabel/io/image_io.h"
#include "scenelabel/io/json_util.h"
#include "scenelabel/util/error.h"
#include "scenelabel/util/fs.h"
#include "scenelabel/util/text.h"

namespace scenelabel {
namespace fs = std::filesystem;
namespace {

struct SunRgbdCalib {
  Eigen::Matrix3d tilt;  // upright depth coordinates from depth coordinates
  PinholeCamera camera;  // fx, fy, cx, cy (size set by the caller)
};

std::vector<double> ReadNumbers(const fs::path& path, const std::string& line_text, int line) {
  std::vector<double> values;
  for (const std::string& field : SplitWhitespace(line_text)) {
    const auto v = ParseDouble(field);
    if (!v || !std::isfinite(*v))
      throw InputError(path.string(), "line " + std::to_string(line),
                       "expected numbers, got '" + field + "'");
    values.push_back(*v);
  }
  return values;
}

// Column-major 3x3 from nine numbers.
Eigen::Matrix3d ColumnMajor(const std::vector<double>& v, size_t first) {
  Eigen::Matrix3d m;
  for (int c = 0; c < 3; ++c)
    for (int r = 0; r < 3; ++r) m(r, c) = v[first + static_cast<size_t>(3 * c + r)];
  return m;
}

SunRgbdCalib ReadSunRgbdCalib(const fs::path& path) {
  const std::vector<std::string> lines = SplitLines(ReadTextFile(path));
  std::vector<double> values;
  for (size_t i = 0; i < lines.size(); ++i) {
    const std::vector<double> row = ReadNumbers(path, lines[i], static_cast<int>(i) + 1);
    values.insert(values.end(), row.begin(), row.end());
  }
  if (values.size() != 18)
    throw InputError(
        path.string(), "",
        "expected Rtilt and K, nine numbers each (18), got " + std::to_string(values.size()));
  SunRgbdCalib calib;
  calib.tilt = ColumnMajor(values, 0);
  if (RotationError(calib.tilt) > 1e-3)
    throw InputError(path.string(), "Rtilt", "expected a rotation matrix");
  const Eigen::Matrix3d k = ColumnMajor(values, 9);
  calib.camera.fx = k(0, 0);
  calib.camera.fy = k(1, 1);
  calib.camera.cx = k(0, 2);
  calib.camera.cy = k(1, 2);
  if (!(calib.camera.fx > 0 && calib.camera.fy > 0) || k(2, 2) != 1.0)
    throw InputError(path.string(), "K", "expected positive focal lengths and K[2][2] = 1");
  return calib;
}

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
SunRgbdBoxes ReadSunRgbdLabels(const fs::path& path, const Eigen::Matrix3d& camera_from_upright) {
  SunRgbdBoxes out;
  const std::vector<std::string> lines = SplitLines(ReadTextFile(path));
  for (size_t i = 0; i < lines.size(); ++i) {
    std::vector<std::string> fields = SplitWhitespace(lines[i]);
    if (fields.empty()) continue;
    const std::string name = fields.front();
    fields.erase(fields.begin());
    std::string rest;
    for (const std::string& f : fields) rest += f + " ";
    const std::vector<double> v = ReadNumbers(path, rest, static_cast<int>(i) + 1);
    const std::string where = "line " + std::to_string(i + 1);
    if (v.size() != 12)
      throw InputError(path.string(), where,
                       "expected a class name and 12 numbers (2D box, centroid, half sizes, "
                       "heading), got " +
                           std::to_string(v.size()));
    const Eigen::Vector3d half_wlh(v[7], v[8], v[9]);
    const Eigen::Vector2d heading(v[10], v[11]);
    if (!(half_wlh.minCoeff() > 0) || half_wlh.maxCoeff() > 100 || !(heading.norm() > 1e-9))
      throw InputError(path.string(), where,
                       "expected positive half sizes under 100 m and a heading direction");
    const Eigen::Vector3d x(heading.x() / heading.norm(), heading.y() / heading.norm(), 0);
    const Eigen::Vector3d up(0, 0, 1);
    Eigen::Matrix3d upright_from_box;  // columns: length, height, up x length
    upright_from_box << x, up, x.cross(up);
    BoxAnnotation box;
    const auto known = std::find(out.class_names.begin(), out.class_names.end(), name);
    box.class_id = static_cast<int>(known - out.class_names.begin());
    if (known == out.class_names.end()) out.class_names.push_back(name);
    box.box.center = camera_from_upright * Eigen::Vector3d(v[4], v[5], v[6]);
    box.box.rotation = Eigen::Quaterniond(camera_from_upright * upright_from_box).normalized();
    box.box.dimensions = 2 * Eigen::Vector3d(half_wlh.y(), half_wlh.z(), half_wlh.x());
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
                       ReadSunRgbdLabels(labels, camera_from_upright).boxes);
  };
  return WriteFramePairs(input, target, options);
}

}  // namespace scenelabel

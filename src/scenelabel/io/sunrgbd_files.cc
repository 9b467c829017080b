#include "scenelabel/io/sunrgbd_files.h"

#include <cmath>

#include "scenelabel/geometry/rigid3d.h"
#include "scenelabel/util/error.h"
#include "scenelabel/util/text.h"

namespace scenelabel {
namespace fs = std::filesystem;
namespace {

std::vector<double> ReadNumbers(const fs::path& path, const std::vector<std::string>& fields,
                                int line) {
  std::vector<double> values;
  for (const std::string& field : fields) {
    const auto v = ParseDouble(field);
    if (!v || !std::isfinite(*v))
      throw InputError(path.string(), "line " + std::to_string(line),
                       "expected finite numbers, got '" + field + "'");
    values.push_back(*v);
  }
  return values;
}

// The 3x3 matrix of nine numbers from `first`, column-major (Eigen's own order).
Eigen::Matrix3d ColumnMajor(const std::vector<double>& v, size_t first) {
  return Eigen::Map<const Eigen::Matrix3d>(v.data() + first);
}

}  // namespace

SunRgbdCalib ReadSunRgbdCalib(const fs::path& path) {
  const std::vector<std::string> lines = SplitLines(ReadTextFile(path));
  std::vector<double> values;
  for (size_t i = 0; i < lines.size() && values.size() <= 18; ++i) {
    const std::vector<double> row =
        ReadNumbers(path, SplitWhitespace(lines[i]), static_cast<int>(i) + 1);
    values.insert(values.end(), row.begin(), row.end());
  }
  if (values.size() != 18)
    throw InputError(
        path.string(), "",
        "expected Rtilt and K, nine numbers each (18), got " + std::to_string(values.size()));
  SunRgbdCalib calib;
  calib.tilt = ColumnMajor(values, 0);
  if (!(RotationError(calib.tilt) <= 1e-3))
    throw InputError(path.string(), "Rtilt", "expected a rotation matrix");
  const Eigen::Matrix3d k = ColumnMajor(values, 9);
  calib.camera.fx = k(0, 0);
  calib.camera.fy = k(1, 1);
  calib.camera.cx = k(0, 2);
  calib.camera.cy = k(1, 2);
  if (!(calib.camera.fx > 0 && calib.camera.fy > 0 && calib.camera.fx < 1e6 &&
        calib.camera.fy < 1e6 && k(2, 2) == 1.0))
    throw InputError(path.string(), "K", "expected positive focal lengths and K[2][2] = 1");
  return calib;
}

std::vector<SunRgbdLabel> ReadSunRgbdLabels(const fs::path& path) {
  std::vector<SunRgbdLabel> labels;
  const std::vector<std::string> lines = SplitLines(ReadTextFile(path));
  for (size_t i = 0; i < lines.size(); ++i) {
    std::vector<std::string> fields = SplitWhitespace(lines[i]);
    if (fields.empty()) continue;
    SunRgbdLabel label;
    label.class_name = fields.front();
    fields.erase(fields.begin());
    const int line = static_cast<int>(i) + 1;
    const std::vector<double> v = ReadNumbers(path, fields, line);
    const std::string where = "line " + std::to_string(line);
    if (v.size() != 12)
      throw InputError(path.string(), where,
                       "expected a class name and 12 numbers (2D box, centroid, half sizes, "
                       "heading), got " +
                           std::to_string(v.size()));
    label.box_2d = Eigen::Vector4d(v[0], v[1], v[2], v[3]);
    label.centroid = Eigen::Vector3d(v[4], v[5], v[6]);
    label.half_width_length_height = Eigen::Vector3d(v[7], v[8], v[9]);
    const Eigen::Vector2d heading(v[10], v[11]);
    const Eigen::Vector3d& half = label.half_width_length_height;
    if (!(half.minCoeff() > 0 && half.maxCoeff() < 100 && label.centroid.norm() < 1e4 &&
          heading.norm() > 1e-9))
      throw InputError(path.string(), where,
                       "expected a centroid within 10 km, positive half sizes under 100 m and a "
                       "heading direction");
    label.heading = heading.normalized();
    labels.push_back(label);
  }
  return labels;
}

}  // namespace scenelabel

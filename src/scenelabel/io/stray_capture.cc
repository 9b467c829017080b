#include "scenelabel/io/stray_capture.h"

#include <cmath>

#include "scenelabel/util/error.h"
#include "scenelabel/util/fs.h"
#include "scenelabel/util/text.h"

namespace scenelabel {

Eigen::Matrix3d ReadCameraMatrixCsv(const std::filesystem::path& path) {
  const std::string p = path.string();
  std::vector<std::string> rows;
  for (const std::string& line : SplitLines(ReadTextFile(path))) {
    if (!Trim(line).empty()) rows.push_back(line);
  }
  if (rows.size() != 3) {
    throw InputError(
        p, "",
        "expected a 3x3 camera matrix (3 lines), got " + std::to_string(rows.size()) + " lines");
  }
  Eigen::Matrix3d k;
  for (int r = 0; r < 3; ++r) {
    const std::vector<std::string> fields = SplitFields(rows[r], ',');
    if (fields.size() != 3) {
      throw InputError(p, "line " + std::to_string(r + 1),
                       "expected a 3x3 camera matrix (3 numbers per line), got " +
                           std::to_string(fields.size()));
    }
    for (int c = 0; c < 3; ++c) {
      const auto v = ParseDouble(fields[c]);
      if (!v || !std::isfinite(*v)) {
        throw InputError(p, "line " + std::to_string(r + 1),
                         "expected a number, got '" + fields[c] + "'");
      }
      k(r, c) = *v;
    }
  }
  if (k(0, 0) <= 0 || k(1, 1) <= 0 || k(1, 0) != 0 || k(2, 0) != 0 || k(2, 1) != 0 ||
      std::abs(k(2, 2) - 1.0) > 1e-9) {
    throw InputError(p, "", "expected a pinhole matrix [fx 0 cx; 0 fy cy; 0 0 1]");
  }
  return k;
}

void WriteCameraMatrixCsv(const std::filesystem::path& path, const Eigen::Matrix3d& k) {
  std::string out;
  for (int r = 0; r < 3; ++r) {
    out +=
        FormatDouble(k(r, 0)) + ", " + FormatDouble(k(r, 1)) + ", " + FormatDouble(k(r, 2)) + "\n";
  }
  WriteFileAtomic(path, out);
}

void WriteImuCsv(const std::filesystem::path& path, const std::vector<ImuSample>& samples) {
  std::string out = "timestamp, a_x, a_y, a_z, alpha_x, alpha_y, alpha_z\n";
  for (const ImuSample& s : samples) {
    out += FormatDouble(s.timestamp);
    for (int i = 0; i < 3; ++i) out += ", " + FormatDouble(s.acceleration_g[i]);
    for (int i = 0; i < 3; ++i) out += ", " + FormatDouble(s.angular_velocity[i]);
    out += "\n";
  }
  WriteFileAtomic(path, out);
}

}  // namespace scenelabel

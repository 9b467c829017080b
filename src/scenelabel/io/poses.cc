#include "scenelabel/io/poses.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "scenelabel/util/error.h"
#include "scenelabel/util/fs.h"
#include "scenelabel/util/text.h"

namespace scenelabel {
namespace {

constexpr const char* kFramesHeader = "timestamp,frame,x,y,z,qx,qy,qz,qw";

double FiniteField(const std::string& field, const std::string& name, const std::string& path,
                   const std::string& where) {
  const std::optional<double> value = ParseDouble(field);
  if (!value) {
    throw InputError(path, where, "expected a number for " + name + ", got '" + field + "'");
  }
  if (!std::isfinite(*value)) {
    throw InputError(path, where, "expected a finite " + name + ", got " + field);
  }
  return *value;
}

std::string Join(const std::vector<std::string>& fields, const char* separator) {
  std::string out;
  for (size_t i = 0; i < fields.size(); ++i) out += (i ? separator : "") + fields[i];
  return out;
}

std::string PoseText(const Rigid3d& pose, const char* separator) {
  const Eigen::Vector3d& t = pose.translation;
  const Eigen::Quaterniond& q = pose.rotation;
  return Join({FormatDouble(t.x()), FormatDouble(t.y()), FormatDouble(t.z()), FormatDouble(q.x()),
               FormatDouble(q.y()), FormatDouble(q.z()), FormatDouble(q.w())},
              separator);
}

}  // namespace

Rigid3d ParsePoseFields(const std::vector<std::string>& fields, size_t first,
                        const std::string& path, const std::string& where) {
  static const char* kNames[] = {"x", "y", "z", "qx", "qy", "qz", "qw"};
  SL_CHECK(fields.size() >= first + 7);
  double v[7];
  for (int i = 0; i < 7; ++i) v[i] = FiniteField(fields[first + i], kNames[i], path, where);
  Eigen::Quaterniond q(v[6], v[3], v[4], v[5]);
  const double norm = q.norm();
  if (std::abs(norm - 1.0) > kUnitQuaternionTolerance) {
    throw InputError(path, where,
                     "expected a unit quaternion, got one of norm " + FormatDouble(norm));
  }
  q.normalize();
  return Rigid3d(q, Eigen::Vector3d(v[0], v[1], v[2]));
}

std::vector<FrameRecord> ReadFramesCsv(const std::filesystem::path& path) {
  const std::vector<std::string> lines = SplitLines(ReadTextFile(path));
  const std::string p = path.string();
  if (lines.empty()) throw InputError(p, "line 1", std::string("expected header ") + kFramesHeader);
  std::string header;
  for (const std::string& f : SplitFields(lines[0], ',')) header += (header.empty() ? "" : ",") + f;
  if (header != kFramesHeader) {
    throw InputError(p, "line 1",
                     std::string("expected header ") + kFramesHeader + ", got '" + lines[0] + "'");
  }
  std::vector<FrameRecord> frames;
  for (size_t i = 1; i < lines.size(); ++i) {
    if (Trim(lines[i]).empty()) continue;
    const std::string where = "line " + std::to_string(i + 1);
    const std::vector<std::string> fields = SplitFields(lines[i], ',');
    if (fields.size() != 9) {
      throw InputError(p, where, "expected 9 fields, got " + std::to_string(fields.size()));
    }
    FrameRecord record;
    record.timestamp = FiniteField(fields[0], "timestamp", p, where);
    const std::optional<long long> frame = ParseInt(fields[1]);
    if (!frame || *frame < 0 || *frame > 99999999) {
      throw InputError(p, where, "expected a frame index, got '" + fields[1] + "'");
    }
    record.frame = static_cast<int>(*frame);
    if (!frames.empty() && record.frame <= frames.back().frame) {
      throw InputError(p, where,
                       "expected increasing frame indices, got " + fields[1] + " after " +
                           std::to_string(frames.back().frame));
    }
    record.world_from_camera = ParsePoseFields(fields, 2, p, where);
    frames.push_back(record);
  }
  return frames;
}

void WriteFramesCsv(const std::filesystem::path& path, const std::vector<FrameRecord>& frames) {
  std::string out = std::string(kFramesHeader) + "\n";
  for (const FrameRecord& f : frames) {
    out += FormatDouble(f.timestamp) + "," + FrameStem(f.frame) + "," +
           PoseText(f.world_from_camera, ",") + "\n";
  }
  WriteFileAtomic(path, out);
}

std::vector<FrameRecord> ReadStrayOdometry(const std::filesystem::path& path, double fps) {
  const std::vector<std::string> lines = SplitLines(ReadTextFile(path));
  const std::string p = path.string();
  if (lines.empty()) throw InputError(p, "", "expected an odometry header, got an empty file");
  const std::vector<std::string> header = SplitFields(lines[0], ',');
  const std::vector<std::string> kNew = {"timestamp", "frame", "x",  "y", "z",
                                         "qx",        "qy",    "qz", "qw"};
  const std::vector<std::string> kOld = {"x", "y", "z", "qx", "qy", "qz", "qw"};
  bool with_frame = false;
  if (header.size() >= kNew.size() && std::equal(kNew.begin(), kNew.end(), header.begin())) {
    with_frame = true;
  } else if (header.size() >= kOld.size() && std::equal(kOld.begin(), kOld.end(), header.begin())) {
    with_frame = false;
  } else {
    throw InputError(p, "line 1",
                     "expected header 'timestamp, frame, x, y, z, qx, qy, qz, qw' (or 'x, y, z, "
                     "qx, qy, qz, qw' before app 1.2), got '" +
                         lines[0] + "'");
  }
  const size_t columns = header.size();
  std::vector<FrameRecord> frames;
  for (size_t i = 1; i < lines.size(); ++i) {
    if (Trim(lines[i]).empty()) continue;
    const std::string where = "line " + std::to_string(i + 1);
    const std::vector<std::string> fields = SplitFields(lines[i], ',');
    if (fields.size() != columns) {
      throw InputError(
          p, where,
          "expected " + std::to_string(columns) + " fields, got " + std::to_string(fields.size()));
    }
    FrameRecord record;
    if (with_frame) {
      record.timestamp = FiniteField(fields[0], "timestamp", p, where);
      const std::optional<long long> frame = ParseInt(fields[1]);
      if (!frame || *frame < 0) {
        throw InputError(p, where, "expected a frame index, got '" + fields[1] + "'");
      }
      record.frame = static_cast<int>(*frame);
    } else {
      record.frame = static_cast<int>(frames.size());
      record.timestamp = fps > 0 ? record.frame / fps : record.frame;
    }
    if (!frames.empty() && record.frame <= frames.back().frame) {
      throw InputError(p, where,
                       "expected increasing frame indices, got " + std::to_string(record.frame) +
                           " after " + std::to_string(frames.back().frame));
    }
    record.world_from_camera = ParsePoseFields(fields, with_frame ? 2 : 0, p, where);
    frames.push_back(record);
  }
  return frames;
}

void WriteStrayOdometry(const std::filesystem::path& path, const std::vector<FrameRecord>& frames) {
  std::string out = "timestamp, frame, x, y, z, qx, qy, qz, qw\n";
  for (const FrameRecord& f : frames) {
    out += FormatDouble(f.timestamp) + ", " + FrameStem(f.frame) + ", " +
           PoseText(f.world_from_camera, ", ") + "\n";
  }
  WriteFileAtomic(path, out);
}

Rigid3d ParsePoseMatrix(const std::vector<double>& v, const std::string& path,
                        const std::string& where) {
  SL_CHECK(v.size() == 16);
  Eigen::Matrix4d m;
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) {
      if (!std::isfinite(v[r * 4 + c])) {
        throw InputError(path, where,
                         "expected finite matrix entries, got " + FormatDouble(v[r * 4 + c]));
      }
      m(r, c) = v[r * 4 + c];
    }
  }
  if ((m.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() > 1e-6) {
    throw InputError(path, where, "expected last matrix row 0 0 0 1");
  }
  const double error = RotationError(m.topLeftCorner<3, 3>());
  if (error > 1e-3) {
    throw InputError(
        path, where,
        "expected a rotation in the top-left 3x3, got one off by " + FormatDouble(error));
  }
  return Rigid3d::FromMatrix(m);
}

std::vector<Rigid3d> ReadTrajectoryLog(const std::filesystem::path& path) {
  const std::vector<std::string> lines = SplitLines(ReadTextFile(path));
  const std::string p = path.string();
  std::vector<Rigid3d> poses;
  size_t i = 0;
  auto next_nonempty = [&]() {
    while (i < lines.size() && Trim(lines[i]).empty()) ++i;
    return i < lines.size();
  };
  while (next_nonempty()) {
    const size_t header_line = i;
    if (SplitWhitespace(lines[i]).size() != 3) {
      throw InputError(p, "line " + std::to_string(i + 1),
                       "expected a header 'id id next_id', got '" + lines[i] + "'");
    }
    ++i;
    std::vector<double> values;
    for (int r = 0; r < 4; ++r) {
      if (!next_nonempty()) {
        throw InputError(p, "line " + std::to_string(header_line + 1),
                         "expected 4 matrix rows after the header, file ends");
      }
      const std::vector<std::string> fields = SplitWhitespace(lines[i]);
      if (fields.size() != 4) {
        throw InputError(p, "line " + std::to_string(i + 1),
                         "expected 4 numbers, got " + std::to_string(fields.size()));
      }
      for (const std::string& f : fields) {
        const std::optional<double> x = ParseDouble(f);
        if (!x) {
          throw InputError(p, "line " + std::to_string(i + 1),
                           "expected a number, got '" + f + "'");
        }
        values.push_back(*x);
      }
      ++i;
    }
    poses.push_back(ParsePoseMatrix(values, p,
                                    "pose " + std::to_string(poses.size()) + " (line " +
                                        std::to_string(header_line + 1) + ")"));
  }
  return poses;
}

void WriteTrajectoryLog(const std::filesystem::path& path, const std::vector<Rigid3d>& poses) {
  std::ostringstream out;
  out.imbue(std::locale::classic());
  for (size_t k = 0; k < poses.size(); ++k) {
    out << k << " " << k << " " << k + 1 << "\n";
    const Eigen::Matrix4d m = poses[k].ToMatrix();
    for (int r = 0; r < 4; ++r) {
      for (int c = 0; c < 4; ++c) out << (c ? " " : "") << FormatDouble(m(r, c));
      out << "\n";
    }
  }
  WriteFileAtomic(path, out.str());
}

std::vector<StampedPose> ReadTumTrajectory(const std::filesystem::path& path) {
  const std::vector<std::string> lines = SplitLines(ReadTextFile(path));
  const std::string p = path.string();
  std::vector<StampedPose> poses;
  for (size_t i = 0; i < lines.size(); ++i) {
    const std::string_view line = Trim(lines[i]);
    if (line.empty() || line.front() == '#') continue;
    const std::string where = "line " + std::to_string(i + 1);
    const std::vector<std::string> fields = SplitWhitespace(line);
    if (fields.size() != 8) {
      throw InputError(p, where,
                       "expected 'timestamp tx ty tz qx qy qz qw', got " +
                           std::to_string(fields.size()) + " fields");
    }
    StampedPose pose;
    pose.timestamp = FiniteField(fields[0], "timestamp", p, where);
    pose.world_from_camera = ParsePoseFields(fields, 1, p, where);
    if (!poses.empty() && pose.timestamp < poses.back().timestamp) {
      throw InputError(p, where, "expected increasing timestamps");
    }
    poses.push_back(pose);
  }
  return poses;
}

void WriteTumTrajectory(const std::filesystem::path& path, const std::vector<StampedPose>& poses) {
  std::string out = "# timestamp tx ty tz qx qy qz qw\n";
  for (const StampedPose& s : poses) {
    out += FormatDouble(s.timestamp) + " " + PoseText(s.world_from_camera, " ") + "\n";
  }
  WriteFileAtomic(path, out);
}

std::optional<Rigid3d> InterpolatePose(const std::vector<StampedPose>& poses, double t,
                                       double max_gap) {
  if (poses.empty() || t < poses.front().timestamp || t > poses.back().timestamp) {
    return std::nullopt;
  }
  const auto it = std::lower_bound(poses.begin(), poses.end(), t,
                                   [](const StampedPose& s, double x) { return s.timestamp < x; });
  if (it->timestamp == t) return it->world_from_camera;
  const StampedPose& b = *it;
  const StampedPose& a = *(it - 1);
  if (b.timestamp - a.timestamp > max_gap) return std::nullopt;
  const double w = (t - a.timestamp) / (b.timestamp - a.timestamp);
  return Rigid3d(a.world_from_camera.rotation.slerp(w, b.world_from_camera.rotation),
                 (1 - w) * a.world_from_camera.translation + w * b.world_from_camera.translation);
}

}  // namespace scenelabel

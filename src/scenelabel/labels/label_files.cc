#include "scenelabel/labels/label_files.h"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>

#include "scenelabel/io/image_io.h"
#include "scenelabel/util/error.h"
#include "scenelabel/util/fs.h"
#include "scenelabel/util/text.h"

namespace scenelabel {
namespace fs = std::filesystem;

std::string Bbox3dHeader() {
  std::string h = "instance,class_id,x,y,z,qx,qy,qz,qw,dx,dy,dz";
  for (int c = 0; c < 8; ++c) h += ",u" + std::to_string(c) + ",v" + std::to_string(c);
  return h;
}

void WriteFrameLabelFiles(const fs::path& dir, const std::string& stem, const FrameLabels& labels,
                          const Annotations& annotations) {
  SL_CHECK(labels.instance.type() == CV_16UC1);
  WriteLabelPng(dir / "instance" / (stem + ".png"), labels.instance);
  cv::Mat semantic(labels.instance.size(), CV_8UC1, cv::Scalar(0));
  for (int row = 0; row < semantic.rows; ++row) {
    const uint16_t* in = labels.instance.ptr<uint16_t>(row);
    uint8_t* out = semantic.ptr<uint8_t>(row);
    for (int col = 0; col < semantic.cols; ++col) {
      if (in[col] == 0) continue;
      const int class_id = annotations.boxes.at(in[col] - 1).class_id;
      out[col] = static_cast<uint8_t>(std::min(255, class_id + 1));
    }
  }
  WriteLabelPng(dir / "semantic" / (stem + ".png"), semantic);

  std::ostringstream b2, b3, kp;
  b2 << kBbox2dHeader << "\n";
  b3 << Bbox3dHeader() << "\n";
  for (const BoxLabel& b : labels.boxes) {
    b2 << b.instance << ',' << b.class_id << ',' << b.visible_box.x_min << ','
       << b.visible_box.y_min << ',' << b.visible_box.x_max << ',' << b.visible_box.y_max << ','
       << b.amodal_box.x_min << ',' << b.amodal_box.y_min << ',' << b.amodal_box.x_max << ','
       << b.amodal_box.y_max << ',' << b.visible_pixels << ',' << FormatDouble(b.visible_fraction)
       << ',' << (b.truncated ? 1 : 0) << "\n";
    const Eigen::Vector3d& t = b.camera_from_box.translation;
    const Eigen::Quaterniond& q = b.camera_from_box.rotation;
    b3 << b.instance << ',' << b.class_id;
    for (double v : {t.x(), t.y(), t.z(), q.x(), q.y(), q.z(), q.w(), b.dimensions.x(),
                     b.dimensions.y(), b.dimensions.z()})
      b3 << ',' << FormatDouble(v);
    for (int c = 0; c < 8; ++c) {
      // A corner behind the camera has no projection: empty fields.
      if (b.corner_depths[c] > 0) {
        b3 << ',' << FormatDouble(b.corners[c].x()) << ',' << FormatDouble(b.corners[c].y());
      } else {
        b3 << ",,";
      }
    }
    b3 << "\n";
  }
  kp << kKeypointsHeader << "\n";
  for (const KeypointLabel& k : labels.keypoints) {
    if (!k.in_image) continue;
    kp << k.index << ',' << k.class_id << ',' << FormatDouble(k.pixel.x()) << ','
       << FormatDouble(k.pixel.y()) << ',' << FormatDouble(k.depth) << ',' << (k.visible ? 1 : 0)
       << "\n";
  }
  if (!annotations.rectangles.empty()) {
    std::ostringstream rc;
    rc << kRectanglesHeader << "\n";
    for (const RectangleLabel& r : labels.rectangles) {
      rc << r.index << ',' << r.class_id;
      for (const Eigen::Vector2d& c : r.corners)
        rc << ',' << FormatDouble(c.x()) << ',' << FormatDouble(c.y());
      rc << "\n";
    }
    WriteTextFile(dir / "rectangles" / (stem + ".csv"), rc.str());
  }
  WriteTextFile(dir / "bbox_2d" / (stem + ".csv"), b2.str());
  WriteTextFile(dir / "bbox_3d" / (stem + ".csv"), b3.str());
  WriteTextFile(dir / "keypoints" / (stem + ".csv"), kp.str());
}

void WriteInstancesJson(const fs::path& path, const Annotations& annotations,
                        const DatasetMetadata& metadata) {
  nlohmann::json instances = nlohmann::json::array();
  for (size_t k = 0; k < annotations.boxes.size(); ++k) {
    const int class_id = annotations.boxes[k].class_id;
    const ClassInfo* info = metadata.Find(class_id);
    instances.push_back({{"value", k + 1},
                         {"class_id", class_id},
                         {"class_name", info ? info->name : ""},
                         {"annotation_index", k}});
  }
  WriteFileAtomic(path, nlohmann::json({{"instances", instances}}).dump(2) + "\n");
}

std::vector<std::string> LabelledStems(const fs::path& labels_dir) {
  const fs::path dir = labels_dir / "instance";
  if (!fs::is_directory(dir)) throw InputError(dir.string(), "", "expected the labels of `scenelabel label`");
  std::vector<std::string> stems;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().extension() == ".png") stems.push_back(e.path().stem().string());
  std::sort(stems.begin(), stems.end());
  return stems;
}

std::vector<Bbox2dRow> ReadBbox2dCsv(const fs::path& path) {
  const std::vector<std::string> lines = SplitLines(ReadTextFile(path));
  if (lines.empty() || Trim(lines[0]).rfind("instance,class_id,x_min,y_min,x_max,y_max", 0) != 0) {
    throw InputError(path.string(), "line 1",
                     "expected a header starting instance,class_id,x_min,y_min,x_max,y_max");
  }
  const std::vector<std::string> header = SplitFields(Trim(lines[0]), ',');
  const bool ours = header.size() >= 13;
  std::vector<Bbox2dRow> rows;
  for (size_t i = 1; i < lines.size(); ++i) {
    const std::string line(Trim(lines[i]));
    if (line.empty()) continue;
    const std::string where = "line " + std::to_string(i + 1);
    const std::vector<std::string> f = SplitFields(line, ',');
    if (f.size() != header.size()) {
      throw InputError(path.string(), where,
                       "expected " + std::to_string(header.size()) + " fields, got " +
                           std::to_string(f.size()));
    }
    auto integer = [&](size_t k) {
      const std::optional<long long> v = ParseInt(f[k]);
      if (!v) throw InputError(path.string(), where, "expected an integer " + header[k] + ", got '" + f[k] + "'");
      return static_cast<int>(*v);
    };
    Bbox2dRow r;
    r.instance = integer(0);
    r.class_id = integer(1);
    r.visible = {integer(2), integer(3), integer(4), integer(5)};
    if (ours) {
      r.amodal = {integer(6), integer(7), integer(8), integer(9)};
      r.visible_pixels = integer(10);
      const std::optional<double> fraction = ParseDouble(f[11]);
      if (!fraction) throw InputError(path.string(), where, "expected a number visible_fraction, got '" + f[11] + "'");
      r.visible_fraction = *fraction;
      r.truncated = integer(12) != 0;
    }
    rows.push_back(r);
  }
  return rows;
}

namespace {

// Rows of a CSV with a fixed header, as fields; empty fields read as NaN.
std::vector<std::vector<double>> ReadNumericCsv(const fs::path& path, const std::string& header) {
  const std::vector<std::string> lines = SplitLines(ReadTextFile(path));
  if (lines.empty() || Trim(lines[0]) != header)
    throw InputError(path.string(), "line 1", "expected the header " + header);
  const size_t columns = SplitFields(header, ',').size();
  std::vector<std::vector<double>> rows;
  for (size_t i = 1; i < lines.size(); ++i) {
    const std::string line(Trim(lines[i]));
    if (line.empty()) continue;
    const std::string where = "line " + std::to_string(i + 1);
    const std::vector<std::string> f = SplitFields(line, ',');
    if (f.size() != columns) {
      throw InputError(path.string(), where,
                       "expected " + std::to_string(columns) + " fields, got " + std::to_string(f.size()));
    }
    std::vector<double> row;
    for (const std::string& field : f) {
      if (field.empty()) {
        row.push_back(std::nan(""));
        continue;
      }
      const std::optional<double> v = ParseDouble(field);
      if (!v) throw InputError(path.string(), where, "expected a number, got '" + field + "'");
      row.push_back(*v);
    }
    rows.push_back(std::move(row));
  }
  return rows;
}

}  // namespace

std::vector<Bbox3dRow> ReadBbox3dCsv(const fs::path& path) {
  std::vector<Bbox3dRow> out;
  for (const std::vector<double>& f : ReadNumericCsv(path, Bbox3dHeader())) {
    Bbox3dRow r;
    r.instance = static_cast<int>(f[0]);
    r.class_id = static_cast<int>(f[1]);
    r.camera_from_box.translation = {f[2], f[3], f[4]};
    r.camera_from_box.rotation = Eigen::Quaterniond(f[8], f[5], f[6], f[7]).normalized();
    r.dimensions = {f[9], f[10], f[11]};
    for (int c = 0; c < 8; ++c) r.corners[c] = {f[12 + 2 * c], f[13 + 2 * c]};
    out.push_back(r);
  }
  return out;
}

std::vector<KeypointRow> ReadKeypointsCsv(const fs::path& path) {
  std::vector<KeypointRow> out;
  for (const std::vector<double>& f : ReadNumericCsv(path, kKeypointsHeader)) {
    KeypointRow r;
    r.index = static_cast<int>(f[0]);
    r.class_id = static_cast<int>(f[1]);
    r.pixel = {f[2], f[3]};
    r.depth = f[4];
    r.visible = f[5] != 0;
    out.push_back(r);
  }
  return out;
}

}  // namespace scenelabel

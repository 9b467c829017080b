#include "scenelabel/io/label_files.h"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <optional>

#include "scenelabel/io/json_util.h"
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

std::vector<LabelledFrame> LabelledFrames(const fs::path& labels_dir) {
  const fs::path dir = labels_dir / "instance";
  if (!fs::is_directory(dir))
    throw InputError(dir.string(), "", "expected the labels of `scenelabel label`");
  std::vector<LabelledFrame> frames;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.path().extension() != ".png") continue;
    const std::string stem = e.path().stem().string();
    const std::optional<long long> frame = ParseInt(stem);
    if (!frame || *frame < 0 || *frame > 999999999) {
      throw InputError(e.path().string(), "",
                       "expected a frame number as the file name (000042.png)");
    }
    frames.push_back({stem, static_cast<int>(*frame)});
  }
  std::sort(frames.begin(), frames.end(),
            [](const LabelledFrame& a, const LabelledFrame& b) { return a.stem < b.stem; });
  return frames;
}

namespace {

// An integer field of a CSV line, in int range.
int CsvInt(const std::string& field, const std::string& name, const fs::path& path,
           const std::string& where) {
  const std::optional<long long> v = ParseInt(field);
  if (!v || *v < -2147483647LL || *v > 2147483647LL)
    throw InputError(path.string(), where, "expected an integer " + name + ", got '" + field + "'");
  return static_cast<int>(*v);
}

}  // namespace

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
      throw InputError(
          path.string(), where,
          "expected " + std::to_string(header.size()) + " fields, got " + std::to_string(f.size()));
    }
    auto integer = [&](size_t k) { return CsvInt(f[k], header[k], path, where); };
    Bbox2dRow r;
    r.instance = integer(0);
    r.class_id = integer(1);
    r.visible = {integer(2), integer(3), integer(4), integer(5)};
    if (ours) {
      r.amodal = {integer(6), integer(7), integer(8), integer(9)};
      r.visible_pixels = integer(10);
      const std::optional<double> fraction = ParseDouble(f[11]);
      if (!fraction || !(*fraction >= 0 && *fraction <= 1))
        throw InputError(path.string(), where,
                         "expected a visible_fraction in 0..1, got '" + f[11] + "'");
      r.visible_fraction = *fraction;
      r.truncated = integer(12) != 0;
    }
    if (r.instance < 0) throw InputError(path.string(), where, "expected an instance >= 0");
    rows.push_back(r);
  }
  return rows;
}

namespace {

// Rows of a CSV with a fixed header, as numbers; empty fields read as NaN where `optional[k]`,
// and the first two columns (instance or index, class_id) must be integers >= 0.
std::vector<std::vector<double>> ReadNumericCsv(const fs::path& path, const std::string& header,
                                                size_t first_optional) {
  const std::vector<std::string> lines = SplitLines(ReadTextFile(path));
  if (lines.empty() || Trim(lines[0]) != header)
    throw InputError(path.string(), "line 1", "expected the header " + header);
  const std::vector<std::string> names = SplitFields(header, ',');
  std::vector<std::vector<double>> rows;
  for (size_t i = 1; i < lines.size(); ++i) {
    const std::string line(Trim(lines[i]));
    if (line.empty()) continue;
    const std::string where = "line " + std::to_string(i + 1);
    const std::vector<std::string> f = SplitFields(line, ',');
    if (f.size() != names.size()) {
      throw InputError(
          path.string(), where,
          "expected " + std::to_string(names.size()) + " fields, got " + std::to_string(f.size()));
    }
    std::vector<double> row;
    for (size_t k = 0; k < f.size(); ++k) {
      if (k < 2) {
        const int v = CsvInt(f[k], names[k], path, where);
        if (v < 0)
          throw InputError(path.string(), where, "expected " + names[k] + " >= 0, got " + f[k]);
        row.push_back(v);
        continue;
      }
      if (f[k].empty() && k >= first_optional) {
        row.push_back(std::nan(""));
        continue;
      }
      const std::optional<double> v = ParseDouble(f[k]);
      if (!v || !std::isfinite(*v))
        throw InputError(path.string(), where,
                         "expected a finite number " + names[k] + ", got '" + f[k] + "'");
      row.push_back(*v);
    }
    rows.push_back(std::move(row));
  }
  return rows;
}

}  // namespace

std::vector<Bbox3dRow> ReadBbox3dCsv(const fs::path& path) {
  std::vector<Bbox3dRow> out;
  for (const std::vector<double>& f : ReadNumericCsv(path, Bbox3dHeader(), 12)) {
    Bbox3dRow r;
    r.instance = static_cast<int>(f[0]);
    r.class_id = static_cast<int>(f[1]);
    r.camera_from_box.translation = {f[2], f[3], f[4]};
    const Eigen::Quaterniond q(f[8], f[5], f[6], f[7]);
    if (!(q.norm() > 1e-6))
      throw InputError(path.string(), "", "expected a unit quaternion qx,qy,qz,qw, got zero");
    r.camera_from_box.rotation = q.normalized();
    r.dimensions = {f[9], f[10], f[11]};
    for (int c = 0; c < 8; ++c) r.corners[c] = {f[12 + 2 * c], f[13 + 2 * c]};
    out.push_back(r);
  }
  return out;
}

std::vector<KeypointRow> ReadKeypointsCsv(const fs::path& path) {
  std::vector<KeypointRow> out;
  for (const std::vector<double>& f : ReadNumericCsv(path, kKeypointsHeader, 6)) {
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

std::vector<LabelInstance> ReadInstancesJson(const fs::path& path) {
  if (!fs::exists(path))
    throw InputError(path.string(), "", "expected the labels of `scenelabel label`; run it first");
  const nlohmann::json j = ReadJsonFile(path);
  const nlohmann::json& items = RequireField(j, "instances", path);
  if (!items.is_array())
    throw InputError(path.string(), "field 'instances'",
                     "expected an array, got " + DescribeJson(items));
  std::vector<LabelInstance> out;
  for (size_t i = 0; i < items.size(); ++i) {
    const nlohmann::json& item = items[i];
    const std::string at = "instances[" + std::to_string(i) + "].";
    LabelInstance inst;
    inst.value = RequireInt(RequireField(item, "value", path), at + "value", path);
    inst.class_id = RequireInt(RequireField(item, "class_id", path), at + "class_id", path);
    if (inst.value < 1 || inst.value > 65535 || inst.class_id < 0)
      throw InputError(path.string(), "field '" + at + "value'",
                       "expected a value in 1..65535 and a class_id >= 0");
    const auto name = item.find("class_name");
    if (name != item.end() && name->is_string()) inst.class_name = name->get<std::string>();
    inst.annotation_index = inst.value - 1;
    const auto index = item.find("annotation_index");
    if (index != item.end())
      inst.annotation_index = RequireInt(*index, at + "annotation_index", path);
    const auto keypoints = item.find("keypoints");
    if (keypoints != item.end()) {
      if (!keypoints->is_array())
        throw InputError(path.string(), "field '" + at + "keypoints'", "expected an array");
      for (const nlohmann::json& k : *keypoints)
        inst.keypoints.push_back(RequireInt(k, at + "keypoints", path));
    }
    out.push_back(std::move(inst));
  }
  return out;
}

}  // namespace scenelabel

#include "scenelabel/io/annotations.h"

#include <cmath>

#include "scenelabel/io/json_util.h"
#include "scenelabel/util/error.h"
#include "scenelabel/util/log.h"
#include "scenelabel/util/text.h"

namespace scenelabel {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

int ReadClassId(const json& item, const std::string& where, const fs::path& path) {
  const bool has_class = item.contains("class_id");
  const bool has_instance = item.contains("instance_id");
  if (!has_class && !has_instance) {
    throw InputError(path.string(), where, "expected 'class_id' or 'instance_id'");
  }
  const int id =
      RequireInt(item[has_class ? "class_id" : "instance_id"], where + ".class_id", path);
  if (id < 0) {
    throw InputError(path.string(), where, "expected class_id >= 0, got " + std::to_string(id));
  }
  return id;
}

Eigen::Vector3d ReadVector3(const json& item, const std::string& key, const std::string& where,
                            const fs::path& path) {
  const std::vector<double> v =
      RequireNumbers(RequireField(item, key, path), 3, where + "." + key, path);
  return {v[0], v[1], v[2]};
}

Eigen::Quaterniond ReadOrientation(const json& item, const std::string& where,
                                   const fs::path& path) {
  if (!item.contains("orientation")) return Eigen::Quaterniond::Identity();
  const json& o = item["orientation"];
  const std::string field = where + ".orientation";
  Eigen::Quaterniond q(RequireNumber(RequireField(o, "w", path), field + ".w", path),
                       RequireNumber(RequireField(o, "x", path), field + ".x", path),
                       RequireNumber(RequireField(o, "y", path), field + ".y", path),
                       RequireNumber(RequireField(o, "z", path), field + ".z", path));
  const double norm = q.norm();
  if (norm < 1e-9) throw InputError(path.string(), field, "expected a unit quaternion, got zero");
  if (std::abs(norm - 1.0) > 1e-6) {
    LogWarning(path.string() + ": " + field + ": quaternion of norm " + FormatDouble(norm) +
               " normalised");
  }
  return q.normalized();
}

json Strip(const json& item, std::initializer_list<const char*> keys) {
  json extra = item;
  for (const char* key : keys) extra.erase(key);
  return extra;
}

// An output item: the unknown fields read with it plus the class under both dialect keys.
json ItemWithClass(const json& extra, int class_id) {
  json item = extra.is_object() ? extra : json::object();
  item["class_id"] = class_id;
  item["instance_id"] = class_id;
  return item;
}

json Vec3Json(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

json OrientationJson(const Eigen::Quaterniond& q) {
  return json{{"w", q.w()}, {"x", q.x()}, {"y", q.y()}, {"z", q.z()}};
}

// The top level of annotations.json and metadata.json is an object (a fuzzer found a bare
// number reaching the unknown-field copy, which erases keys).
void RequireObject(const json& root, const fs::path& path) {
  if (!root.is_object())
    throw InputError(path.string(), "", "expected a JSON object, got " + DescribeJson(root));
}

const json& ListOrEmpty(const json& root, const char* key, const fs::path& path) {
  static const json kEmpty = json::array();
  if (!root.contains(key) || root[key].is_null()) return kEmpty;
  if (!root[key].is_array()) {
    throw InputError(path.string(), std::string("field '") + key + "'",
                     "expected an array, got " + DescribeJson(root[key]));
  }
  return root[key];
}

BoxAnnotation ParseBox(const json& item, const std::string& where, const fs::path& path,
                       std::initializer_list<const char*> also_known) {
  BoxAnnotation box;
  box.class_id = ReadClassId(item, where, path);
  box.box.center = ReadVector3(item, "position", where, path);
  box.box.rotation = ReadOrientation(item, where, path);
  box.box.dimensions = ReadVector3(item, "dimensions", where, path);
  if ((box.box.dimensions.array() <= 0).any()) {
    throw InputError(path.string(), where + ".dimensions",
                     "expected positive extents, got [" + FormatDouble(box.box.dimensions.x()) +
                         ", " + FormatDouble(box.box.dimensions.y()) + ", " +
                         FormatDouble(box.box.dimensions.z()) + "]");
  }
  box.extra = Strip(item, {"class_id", "instance_id", "position", "orientation", "dimensions"});
  for (const char* key : also_known) box.extra.erase(key);
  return box;
}

json BoxJson(const BoxAnnotation& b) {
  json item = ItemWithClass(b.extra, b.class_id);
  item["position"] = Vec3Json(b.box.center);
  item["orientation"] = OrientationJson(b.box.rotation);
  item["dimensions"] = Vec3Json(b.box.dimensions);
  return item;
}

}  // namespace

Annotations ParseAnnotations(const json& root, const fs::path& path) {
  RequireObject(root, path);
  Annotations out;
  const json& boxes = ListOrEmpty(root, "bounding_boxes", path);
  for (size_t i = 0; i < boxes.size(); ++i)
    out.boxes.push_back(ParseBox(boxes[i], "bounding_boxes[" + std::to_string(i) + "]", path, {}));
  const json& keypoints = ListOrEmpty(root, "keypoints", path);
  for (size_t i = 0; i < keypoints.size(); ++i) {
    const std::string where = "keypoints[" + std::to_string(i) + "]";
    KeypointAnnotation kp;
    kp.class_id = ReadClassId(keypoints[i], where, path);
    kp.position = ReadVector3(keypoints[i], "position", where, path);
    kp.extra = Strip(keypoints[i], {"class_id", "instance_id", "position"});
    out.keypoints.push_back(std::move(kp));
  }
  const json& rectangles = ListOrEmpty(root, "rectangles", path);
  for (size_t i = 0; i < rectangles.size(); ++i) {
    const std::string where = "rectangles[" + std::to_string(i) + "]";
    RectangleAnnotation rect;
    rect.class_id = ReadClassId(rectangles[i], where, path);
    rect.center = ReadVector3(rectangles[i], "center", where, path);
    rect.rotation = ReadOrientation(rectangles[i], where, path);
    const std::vector<double> size =
        RequireNumbers(RequireField(rectangles[i], "size", path), 2, where + ".size", path);
    rect.size = {size[0], size[1]};
    if ((rect.size.array() <= 0).any()) {
      throw InputError(path.string(), where + ".size", "expected positive width and height");
    }
    rect.extra = Strip(rectangles[i], {"class_id", "instance_id", "center", "orientation", "size"});
    out.rectangles.push_back(std::move(rect));
  }
  const json& proposals = ListOrEmpty(root, "proposals", path);
  for (size_t i = 0; i < proposals.size(); ++i) {
    const std::string where = "proposals[" + std::to_string(i) + "]";
    ProposalAnnotation p;
    p.box = ParseBox(proposals[i], where, path, {"score"});
    p.score = RequireNumber(RequireField(proposals[i], "score", path), where + ".score", path);
    if (!(p.score >= 0 && p.score <= 1))
      throw InputError(path.string(), where + ".score",
                       "expected a score in 0..1, got " + FormatDouble(p.score));
    out.proposals.push_back(std::move(p));
  }
  out.extra = Strip(root, {"bounding_boxes", "keypoints", "rectangles", "proposals"});
  return out;
}

Annotations ReadAnnotations(const fs::path& path) {
  return ParseAnnotations(ReadJsonFile(path), path);
}

json AnnotationsToJson(const Annotations& a) {
  json root = a.extra.is_object() ? a.extra : json::object();
  json boxes = json::array();
  for (const BoxAnnotation& b : a.boxes) boxes.push_back(BoxJson(b));
  json keypoints = json::array();
  for (const KeypointAnnotation& k : a.keypoints) {
    json item = ItemWithClass(k.extra, k.class_id);
    item["position"] = Vec3Json(k.position);
    keypoints.push_back(std::move(item));
  }
  json rectangles = json::array();
  for (const RectangleAnnotation& r : a.rectangles) {
    json item = ItemWithClass(r.extra, r.class_id);
    item["center"] = Vec3Json(r.center);
    item["orientation"] = OrientationJson(r.rotation);
    item["size"] = {r.size.x(), r.size.y()};
    rectangles.push_back(std::move(item));
  }
  root["bounding_boxes"] = std::move(boxes);
  root["keypoints"] = std::move(keypoints);
  root["rectangles"] = std::move(rectangles);
  if (!a.proposals.empty()) {
    json proposals = json::array();
    for (const ProposalAnnotation& p : a.proposals) {
      json item = BoxJson(p.box);
      item["score"] = p.score;
      proposals.push_back(std::move(item));
    }
    root["proposals"] = std::move(proposals);
  }
  return root;
}

void WriteAnnotations(const fs::path& path, const Annotations& annotations) {
  WriteJsonFile(path, AnnotationsToJson(annotations), /*keep_backup=*/true);
}

const ClassInfo* DatasetMetadata::Find(int class_id) const {
  for (const ClassInfo& c : classes) {
    if (c.class_id == class_id) return &c;
  }
  return nullptr;
}

DatasetMetadata ParseMetadata(const json& root, const fs::path& path) {
  RequireObject(root, path);
  DatasetMetadata out;
  const json& instances = ListOrEmpty(root, "instances", path);
  for (size_t i = 0; i < instances.size(); ++i) {
    const std::string where = "instances[" + std::to_string(i) + "]";
    ClassInfo info;
    info.class_id = ReadClassId(instances[i], where, path);
    if (instances[i].contains("name")) {
      if (!instances[i]["name"].is_string()) {
        throw InputError(path.string(), where + ".name", "expected a string");
      }
      info.name = instances[i]["name"].get<std::string>();
    } else {
      info.name = "class " + std::to_string(info.class_id);
    }
    if (instances[i].contains("size")) {
      info.size = ReadVector3(instances[i], "size", where, path);
      if ((info.size.array() <= 0).any()) {
        throw InputError(path.string(), where + ".size", "expected positive extents");
      }
    }
    if (out.Find(info.class_id) != nullptr) {
      throw InputError(path.string(), where,
                       "class_id " + std::to_string(info.class_id) + " appears twice");
    }
    info.extra = Strip(instances[i], {"class_id", "instance_id", "name", "size"});
    out.classes.push_back(std::move(info));
  }
  if (root.contains("num_classes")) {
    const int n = RequireInt(root["num_classes"], "num_classes", path);
    if (n < static_cast<int>(out.classes.size())) {
      throw InputError(
          path.string(), "field 'num_classes'",
          "expected at least " + std::to_string(out.classes.size()) + ", got " + std::to_string(n));
    }
  }
  out.extra = Strip(root, {"num_classes", "instances"});
  return out;
}

DatasetMetadata ReadMetadata(const fs::path& path) {
  return ParseMetadata(ReadJsonFile(path), path);
}

json MetadataToJson(const DatasetMetadata& m) {
  json root = m.extra.is_object() ? m.extra : json::object();
  json instances = json::array();
  for (const ClassInfo& c : m.classes) {
    json item = ItemWithClass(c.extra, c.class_id);
    item["name"] = c.name;
    item["size"] = Vec3Json(c.size);
    instances.push_back(std::move(item));
  }
  root["num_classes"] = static_cast<int>(m.classes.size());
  root["instances"] = std::move(instances);
  return root;
}

void WriteMetadata(const fs::path& path, const DatasetMetadata& metadata) {
  WriteJsonFile(path, MetadataToJson(metadata), /*keep_backup=*/true);
}

}  // namespace scenelabel

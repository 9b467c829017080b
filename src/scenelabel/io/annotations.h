// annotations.json of a scene and metadata.json of a dataset (FORMATS.md §3). Both dialects are
// read (`class_id` or the older `instance_id` for the class); both keys are written with the same
// value. Unknown fields, at the top level and in every item, survive a read-modify-write.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "scenelabel/geometry/oriented_box.h"

namespace scenelabel {

struct BoxAnnotation {
  int class_id = 0;
  OrientedBox box;  // position, orientation world_from_box, dimensions
  nlohmann::json extra = nlohmann::json::object();
};

struct KeypointAnnotation {
  int class_id = 0;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  nlohmann::json extra = nlohmann::json::object();
};

// A planar rectangle: local x along width (size[0]), local y along height, local z = normal.
struct RectangleAnnotation {
  int class_id = 0;
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();  // world_from_rectangle
  Eigen::Vector2d size = Eigen::Vector2d::Zero();
  nlohmann::json extra = nlohmann::json::object();
};

// A box `scenelabel propose` found, in the top-level `proposals` list: not a label until it is
// accepted into `bounding_boxes` (label and Stray's readers ignore the list). Its class is the
// one whose metadata size fits best; score in 0..1.
struct ProposalAnnotation {
  BoxAnnotation box;
  double score = 0.0;
};

struct Annotations {
  std::vector<BoxAnnotation> boxes;
  std::vector<KeypointAnnotation> keypoints;
  std::vector<RectangleAnnotation> rectangles;
  std::vector<ProposalAnnotation> proposals;  // written only when there are any
  nlohmann::json extra = nlohmann::json::object();
};

// Validates: finite numbers, dimensions > 0, class ids >= 0. A quaternion that is not unit length
// is normalised with a warning naming the item. Throws InputError naming file and item.
Annotations ReadAnnotations(const std::filesystem::path& path);
Annotations ParseAnnotations(const nlohmann::json& json, const std::filesystem::path& path);
nlohmann::json AnnotationsToJson(const Annotations& annotations);
// Atomic save; the previous file is kept as annotations.json.bak.
void WriteAnnotations(const std::filesystem::path& path, const Annotations& annotations);

struct ClassInfo {
  int class_id = 0;
  std::string name;
  Eigen::Vector3d size = Eigen::Vector3d(0.2, 0.2, 0.2);  // default box size, metres
  nlohmann::json extra = nlohmann::json::object();
};

struct DatasetMetadata {
  std::vector<ClassInfo> classes;
  nlohmann::json extra = nlohmann::json::object();

  // The class with this id, or nullptr.
  const ClassInfo* Find(int class_id) const;
};

DatasetMetadata ReadMetadata(const std::filesystem::path& path);
DatasetMetadata ParseMetadata(const nlohmann::json& json, const std::filesystem::path& path);
nlohmann::json MetadataToJson(const DatasetMetadata& metadata);
void WriteMetadata(const std::filesystem::path& path, const DatasetMetadata& metadata);

}  // namespace scenelabel

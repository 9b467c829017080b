#include "scenelabel/io/scene_layout.h"

#include <algorithm>

#include "scenelabel/io/json_util.h"
#include "scenelabel/util/error.h"
#include "scenelabel/util/text.h"

namespace scenelabel {

std::string PoseSourceName(PoseSource source) {
  switch (source) {
    case PoseSource::kOdometry:
      return "odometry";
    case PoseSource::kGroundTruth:
      return "ground_truth";
    case PoseSource::kNone:
      return "none";
  }
  return "none";
}

CaptureInfo ReadCaptureInfo(const std::filesystem::path& path) {
  const nlohmann::json json = ReadJsonFile(path);
  CaptureInfo info;
  auto string_field = [&](const char* key) {
    const nlohmann::json& v = RequireField(json, key, path);
    if (!v.is_string())
      throw InputError(path.string(), std::string("field '") + key + "'", "expected a string");
    return v.get<std::string>();
  };
  info.source_format = string_field("source_format");
  info.source_path = json.value("source_path", "");
  const std::string pose = string_field("pose_source");
  if (pose == "odometry")
    info.pose_source = PoseSource::kOdometry;
  else if (pose == "ground_truth")
    info.pose_source = PoseSource::kGroundTruth;
  else if (pose == "none")
    info.pose_source = PoseSource::kNone;
  else
    throw InputError(path.string(), "field 'pose_source'",
                     "expected odometry, ground_truth or none, got '" + pose + "'");
  info.gravity_aligned = json.value("gravity_aligned", false);
  info.has_color = json.value("has_color", true);
  info.every = json.value("every", 1);
  info.confidence_threshold = json.value("confidence_threshold", -1);
  info.extra = json;
  for (const char* key : {"source_format", "source_path", "pose_source", "gravity_aligned",
                          "has_color", "every", "confidence_threshold"}) {
    info.extra.erase(key);
  }
  return info;
}

void WriteCaptureInfo(const std::filesystem::path& path, const CaptureInfo& info) {
  nlohmann::json json = info.extra.is_object() ? info.extra : nlohmann::json::object();
  json["source_format"] = info.source_format;
  json["source_path"] = info.source_path;
  json["pose_source"] = PoseSourceName(info.pose_source);
  json["gravity_aligned"] = info.gravity_aligned;
  json["has_color"] = info.has_color;
  json["every"] = info.every;
  json["confidence_threshold"] = info.confidence_threshold;
  WriteJsonFile(path, json);
}

std::filesystem::path LabelsLayout::ObjectMesh(int instance) const {
  return ObjectsDir() / (FrameStem(instance) + ".ply");
}

std::vector<std::filesystem::path> LabelsLayout::FrameDirs(bool with_rectangles) const {
  std::vector<std::filesystem::path> dirs = {InstanceDir(), SemanticDir(), Bbox2dDir(), Bbox3dDir(),
                                             KeypointsDir()};
  if (with_rectangles) dirs.push_back(RectanglesDir());
  return dirs;
}

GroundTruthLayout CaptureGroundTruth(const std::filesystem::path& capture) {
  return GroundTruthLayout(capture / "ground_truth");
}

std::filesystem::path DatasetMetadataPath(const std::filesystem::path& dataset) {
  return dataset / "metadata.json";
}

std::filesystem::path SceneLayout::FindMetadata() const {
  namespace fs = std::filesystem;
  if (fs::exists(DatasetMetadataPath(root))) return DatasetMetadataPath(root);
  const fs::path parent = fs::absolute(root).lexically_normal().parent_path();
  const fs::path dataset = root.filename().empty() ? parent.parent_path() : parent;
  if (fs::exists(DatasetMetadataPath(dataset))) return DatasetMetadataPath(dataset);
  return {};
}

std::string SceneLayout::Name() const {
  const std::filesystem::path normal = std::filesystem::absolute(root).lexically_normal();
  return normal.filename().empty() ? normal.parent_path().filename().string()
                                   : normal.filename().string();
}

std::vector<std::filesystem::path> ScenesIn(const std::filesystem::path& path) {
  if (!std::filesystem::is_directory(path))
    throw InputError(path.string(), "", "expected a scene or dataset folder");
  if (std::filesystem::exists(SceneLayout(path).FramesCsv())) return {path};
  std::vector<std::filesystem::path> scenes;
  for (const auto& entry : std::filesystem::directory_iterator(path)) {
    const bool hidden = entry.path().filename().string().rfind('.', 0) == 0;
    if (!hidden && entry.is_directory() &&
        std::filesystem::exists(SceneLayout(entry.path()).FramesCsv()))
      scenes.push_back(entry.path());
  }
  std::sort(scenes.begin(), scenes.end());
  if (scenes.empty())
    throw InputError(path.string(), "",
                     "expected a scene folder (with frames.csv) or a dataset of them");
  return scenes;
}

}  // namespace scenelabel

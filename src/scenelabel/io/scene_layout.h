// Where each file of a scene folder lives (FORMATS.md §2). The only place that knows the names.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace scenelabel {

struct SceneLayout {
  std::filesystem::path root;

  explicit SceneLayout(std::filesystem::path scene_root) : root(std::move(scene_root)) {}

  std::filesystem::path ColorDir() const { return root / "color"; }
  std::filesystem::path DepthDir() const { return root / "depth"; }
  std::filesystem::path ConfidenceDir() const { return root / "confidence"; }
  std::filesystem::path ColorPath(const std::string& stem) const {
    return ColorDir() / (stem + ".jpg");
  }
  std::filesystem::path DepthPath(const std::string& stem) const {
    return DepthDir() / (stem + ".png");
  }
  std::filesystem::path ConfidencePath(const std::string& stem) const {
    return ConfidenceDir() / (stem + ".png");
  }
  std::filesystem::path FramesCsv() const { return root / "frames.csv"; }
  std::filesystem::path Intrinsics() const { return root / "camera_intrinsics.json"; }
  std::filesystem::path CaptureInfo() const { return root / "capture.json"; }
  std::filesystem::path SceneDir() const { return root / "scene"; }
  std::filesystem::path TrajectoryLog() const { return SceneDir() / "trajectory.log"; }
  std::filesystem::path IntegratedMesh() const { return SceneDir() / "integrated.ply"; }
  std::filesystem::path Cloud() const { return SceneDir() / "cloud.ply"; }
  std::filesystem::path Annotations() const { return root / "annotations.json"; }
  std::filesystem::path LabelsDir() const { return root / "labels"; }
  // Ground truth that came with the input (TUM/7-Scenes poses) or from `synth`.
  std::filesystem::path GroundTruthDir() const { return root / "ground_truth"; }
  std::filesystem::path GroundTruthFrames() const { return GroundTruthDir() / "frames.csv"; }
};

// A scene folder itself (it has frames.csv), or the scene folders of a dataset, sorted; throws
// InputError naming the path otherwise.
std::vector<std::filesystem::path> ScenesIn(const std::filesystem::path& path);

// capture.json: how a scene was imported, so later stages know what the poses in frames.csv are.
enum class PoseSource { kOdometry, kGroundTruth, kNone };

struct CaptureInfo {
  std::string source_format;  // "stray", "tum", "redwood", "7scenes"
  std::string source_path;
  PoseSource pose_source = PoseSource::kNone;
  bool gravity_aligned = false;  // +y up (phone captures)
  bool has_color = true;
  int every = 1;
  int confidence_threshold = -1;  // -1 = no confidence maps
  nlohmann::json extra = nlohmann::json::object();
};

std::string PoseSourceName(PoseSource source);
CaptureInfo ReadCaptureInfo(const std::filesystem::path& path);
void WriteCaptureInfo(const std::filesystem::path& path, const CaptureInfo& info);

}  // namespace scenelabel

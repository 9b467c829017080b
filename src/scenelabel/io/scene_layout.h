// Where each file of a scene folder lives (FORMATS.md §2). The only place that knows the names.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace scenelabel {

// The files of a labels folder (FORMATS.md §4), where `label` writes them: at the final place
// (<scene>/labels) or in its staging folder.
struct LabelsLayout {
  std::filesystem::path root;

  explicit LabelsLayout(std::filesystem::path labels_root) : root(std::move(labels_root)) {}

  std::filesystem::path InstanceDir() const { return root / "instance"; }
  std::filesystem::path SemanticDir() const { return root / "semantic"; }
  std::filesystem::path Bbox2dDir() const { return root / "bbox_2d"; }
  std::filesystem::path Bbox3dDir() const { return root / "bbox_3d"; }
  std::filesystem::path KeypointsDir() const { return root / "keypoints"; }
  std::filesystem::path RectanglesDir() const { return root / "rectangles"; }
  // Each box's own label geometry (its triangles, in the box frame, metres): <instance>.ply.
  std::filesystem::path ObjectsDir() const { return root / "objects"; }
  std::filesystem::path InstancePng(const std::string& stem) const {
    return InstanceDir() / (stem + ".png");
  }
  std::filesystem::path SemanticPng(const std::string& stem) const {
    return SemanticDir() / (stem + ".png");
  }
  std::filesystem::path Bbox2dCsv(const std::string& stem) const {
    return Bbox2dDir() / (stem + ".csv");
  }
  std::filesystem::path Bbox3dCsv(const std::string& stem) const {
    return Bbox3dDir() / (stem + ".csv");
  }
  std::filesystem::path KeypointsCsv(const std::string& stem) const {
    return KeypointsDir() / (stem + ".csv");
  }
  std::filesystem::path RectanglesCsv(const std::string& stem) const {
    return RectanglesDir() / (stem + ".csv");
  }
  std::filesystem::path ObjectMesh(int instance) const;
  std::filesystem::path InstancesJson() const { return root / "instances.json"; }
  std::filesystem::path Report() const { return root / "label_report.json"; }
  // The per-frame sub-folders `label` creates (rectangles/ only when there are rectangles).
  std::vector<std::filesystem::path> FrameDirs(bool with_rectangles) const;
};

// The outputs of `integrate` in <scene>/scene (or its staging folder).
struct ReconLayout {
  std::filesystem::path root;

  explicit ReconLayout(std::filesystem::path scene_dir) : root(std::move(scene_dir)) {}

  std::filesystem::path TrajectoryLog() const { return root / "trajectory.log"; }
  std::filesystem::path IntegratedMesh() const { return root / "integrated.ply"; }
  std::filesystem::path Cloud() const { return root / "cloud.ply"; }
  std::filesystem::path Report() const { return root / "integrate_report.json"; }
  // The scene's up where the capture has no gravity (segment/scene_up.h), once estimated.
  std::filesystem::path Up() const { return root / "up.json"; }
};

// Ground truth that came with the input (TUM/7-Scenes poses) or from `synth`: <root>/ground_truth.
struct GroundTruthLayout {
  std::filesystem::path root;

  explicit GroundTruthLayout(std::filesystem::path dir) : root(std::move(dir)) {}

  std::filesystem::path Frames() const { return root / "frames.csv"; }
  std::filesystem::path SceneMesh() const { return root / "scene.ply"; }
  std::filesystem::path Boxes() const { return root / "boxes.json"; }
  std::filesystem::path Distractors() const { return root / "distractors.json"; }
  std::filesystem::path SynthInfo() const { return root / "synth.json"; }
  std::filesystem::path InstanceDir() const { return root / "instance"; }
  std::filesystem::path InstancePng(const std::string& stem) const {
    return InstanceDir() / (stem + ".png");
  }
};

// The ground truth a raw capture brings (synth's captures; import copies it into the scene as
// the scene's own ground_truth/).
GroundTruthLayout CaptureGroundTruth(const std::filesystem::path& capture);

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
  ReconLayout Recon() const { return ReconLayout(SceneDir()); }
  std::filesystem::path Up() const { return Recon().Up(); }
  std::filesystem::path TrajectoryLog() const { return Recon().TrajectoryLog(); }
  std::filesystem::path IntegratedMesh() const { return Recon().IntegratedMesh(); }
  std::filesystem::path Cloud() const { return Recon().Cloud(); }
  std::filesystem::path IntegrateReport() const { return Recon().Report(); }
  std::filesystem::path Annotations() const { return root / "annotations.json"; }
  std::filesystem::path LabelsDir() const { return root / "labels"; }
  LabelsLayout Labels() const { return LabelsLayout(LabelsDir()); }
  std::filesystem::path GroundTruthDir() const { return CaptureGroundTruth(root).root; }
  GroundTruthLayout GroundTruth() const { return GroundTruthLayout(GroundTruthDir()); }
  std::filesystem::path GroundTruthFrames() const { return GroundTruth().Frames(); }
  // The metadata.json that belongs to the scene: <scene>/metadata.json, else the dataset's
  // beside the scene folder. Empty when there is none.
  std::filesystem::path FindMetadata() const;
  // A scene's name: its folder's name.
  std::string Name() const;
  // `scenelabel batch`'s record that a stage succeeded on the scene: .stamps/<stage>.json.
  std::filesystem::path StampsDir() const { return root / ".stamps"; }
  std::filesystem::path Stamp(const std::string& stage) const {
    return StampsDir() / (stage + ".json");
  }
};

// What `scenelabel batch` keeps in a dataset folder, under <dataset>/.batch (hidden, so never a
// scene): the lock, the config and scene list of the batch, per-task logs and state, the Slurm
// scripts and job ids, the file-hash cache and the export's stamp.
struct BatchLayout {
  std::filesystem::path dataset;

  explicit BatchLayout(std::filesystem::path dataset_root) : dataset(std::move(dataset_root)) {}

  std::filesystem::path Root() const { return dataset / ".batch"; }
  std::filesystem::path Lock() const { return Root() / "lock"; }
  std::filesystem::path Config() const { return Root() / "config.json"; }
  std::filesystem::path Scenes() const { return Root() / "scenes.json"; }
  // The file-hash cache of one scene's inputs (and of the dataset-wide task).
  std::filesystem::path HashCache(const std::string& scene) const {
    return Root() / "hashes" / (scene + ".json");
  }
  std::filesystem::path TaskDir(const std::string& scene) const { return Root() / "tasks" / scene; }
  std::filesystem::path TaskLog(const std::string& scene, const std::string& stage) const {
    return TaskDir(scene) / (stage + ".log");
  }
  std::filesystem::path TaskFailed(const std::string& scene, const std::string& stage) const {
    return TaskDir(scene) / (stage + ".failed.json");
  }
  std::filesystem::path TaskRunning(const std::string& scene, const std::string& stage) const {
    return TaskDir(scene) / (stage + ".running.json");
  }
  std::filesystem::path SlurmDir() const { return Root() / "slurm"; }
  std::filesystem::path SlurmScript(const std::string& stage) const {
    return SlurmDir() / (stage + ".sbatch");
  }
  std::filesystem::path SlurmJobs() const { return SlurmDir() / "jobs.json"; }
  std::filesystem::path ExportStamp() const { return Root() / "export.stamp.json"; }
  // The export's log, failure and running records sit in TaskDir(kDatasetTask).
  static constexpr const char* kDatasetTask = "_dataset";
  // Where the export writes unless the config says otherwise.
  std::filesystem::path DefaultExportOut() const { return dataset / "export"; }
};

// metadata.json of a dataset folder (the file `import` writes beside its scenes).
std::filesystem::path DatasetMetadataPath(const std::filesystem::path& dataset);

// A scene folder itself (it has frames.csv), or the scene folders of a dataset, sorted; throws
// InputError naming the path otherwise. Hidden folders (a staged `.name.partial-*` left by a
// killed run, or a replaced `.name.old-*`) are never scenes.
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

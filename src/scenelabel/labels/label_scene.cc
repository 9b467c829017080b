#include "scenelabel/labels/label_scene.h"

#include <tbb/parallel_for.h>

#include <atomic>
#include <chrono>
#include <mutex>
#include <nlohmann/json.hpp>
#include <set>

#include "scenelabel/io/camera_intrinsics.h"
#include "scenelabel/io/json_util.h"
#include "scenelabel/io/ply_io.h"
#include "scenelabel/io/reports.h"
#include "scenelabel/io/poses.h"
#include "scenelabel/io/scene_layout.h"
#include "scenelabel/labels/frame_labeler.h"
#include "scenelabel/labels/label_files.h"
#include "scenelabel/recon/scene_frames.h"
#include "scenelabel/util/error.h"
#include "scenelabel/util/fs.h"
#include "scenelabel/util/log.h"
#include "scenelabel/util/progress.h"
#include "scenelabel/util/text.h"

namespace scenelabel {
namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;
double Since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// Every class used by an annotation must be in metadata.json.
void CheckClasses(const Annotations& a, const DatasetMetadata& metadata, const fs::path& path,
                  const fs::path& metadata_path) {
  std::string known;
  for (const ClassInfo& c : metadata.classes) known += (known.empty() ? "" : ", ") + std::to_string(c.class_id);
  auto check = [&](int class_id, const std::string& where) {
    if (metadata.Find(class_id)) return;
    throw InputError(path.string(), where,
                     "class_id " + std::to_string(class_id) + " is not in " + metadata_path.string() +
                         " (classes: " + (known.empty() ? "none" : known) + ")");
  };
  for (size_t i = 0; i < a.boxes.size(); ++i) check(a.boxes[i].class_id, "bounding_boxes[" + std::to_string(i) + "]");
  for (size_t i = 0; i < a.keypoints.size(); ++i) check(a.keypoints[i].class_id, "keypoints[" + std::to_string(i) + "]");
  for (size_t i = 0; i < a.rectangles.size(); ++i) check(a.rectangles[i].class_id, "rectangles[" + std::to_string(i) + "]");
}

}  // namespace

void LabelOptions::Validate() const {
  if (every < 1) throw InputError("--every", "", "expected an integer >= 1");
  if (!(min_fitness >= 0 && min_fitness <= 1)) throw InputError("--min-fitness", "", "expected a number in 0..1");
  if (!(depth_check_m >= 0 && depth_check_m < 10)) throw InputError("--depth-check", "", "expected metres in [0, 10)");
  if (!(fine.voxel_size >= 0.001 && fine.voxel_size <= 0.05))
    throw InputError("--fine-voxel", "", "expected metres in 0.001..0.05");
}

// A path as the report keeps it: relative to the scene when it lies inside it, so a dataset that is
// moved or copied still reads its own files.
std::string PathInScene(const fs::path& path, const fs::path& scene) {
  if (path.empty()) return "";
  const fs::path absolute = fs::absolute(path).lexically_normal();
  const fs::path relative = absolute.lexically_relative(fs::absolute(scene).lexically_normal());
  return !relative.empty() && *relative.begin() != ".." ? relative.generic_string() : absolute.string();
}

LabelResult LabelScene(const fs::path& scene, const LabelOptions& options) {
  options.Validate();
  const SceneLayout layout(scene);
  LabelResult result;

  // 1. Inputs, all checked before anything is written.
  if (!fs::exists(layout.FramesCsv()))
    throw InputError(layout.FramesCsv().string(), "", "expected an imported scene (run `scenelabel import`)");
  const std::vector<FrameRecord> records = ReadFramesCsv(layout.FramesCsv());
  const CameraIntrinsics intrinsics = ReadCameraIntrinsics(layout.Intrinsics());
  if (!fs::exists(layout.TrajectoryLog()))
    throw InputError(layout.TrajectoryLog().string(), "", "expected the poses of `scenelabel integrate`; run it first");
  const std::vector<Rigid3d> poses = ReadTrajectoryLog(layout.TrajectoryLog());
  if (poses.size() != records.size()) {
    throw InputError(layout.TrajectoryLog().string(), "",
                     "expected " + std::to_string(records.size()) + " poses (one per row of " +
                         layout.FramesCsv().string() + "), got " + std::to_string(poses.size()));
  }
  if (!fs::exists(layout.IntegratedMesh()))
    throw InputError(layout.IntegratedMesh().string(), "", "expected the mesh of `scenelabel integrate`; run it first");
  const fs::path annotations_path = options.annotations.empty() ? layout.Annotations() : options.annotations;
  if (!fs::exists(annotations_path)) {
    throw InputError(annotations_path.string(), "",
                     "expected the scene's annotations (draw boxes in `scenelabel studio`)");
  }
  const Annotations annotations = ReadAnnotations(annotations_path);
  if (annotations.boxes.empty() && annotations.keypoints.empty() && annotations.rectangles.empty()) {
    throw InputError(annotations_path.string(), "",
                     "expected at least one box, keypoint or rectangle; the scene is not annotated");
  }
  if (annotations.boxes.size() > 65535)
    throw InputError(annotations_path.string(), "bounding_boxes", "expected at most 65535 boxes");
  DatasetMetadata metadata;
  const fs::path metadata_path = layout.FindMetadata();
  if (metadata_path.empty()) {
    LogWarning(scene.string() + ": no metadata.json beside the scene; class names stay empty");
  } else {
    metadata = ReadMetadata(metadata_path);
    CheckClasses(annotations, metadata, annotations_path, metadata_path);
  }

  // Which frames: --frames, then --every, minus those integrate could not confirm.
  const int n = static_cast<int>(records.size());
  std::vector<int> chosen;
  if (options.frames.empty()) {
    for (int i = 0; i < n; ++i) chosen.push_back(i);
  } else {
    std::set<int> wanted(options.frames.begin(), options.frames.end());
    for (int i = 0; i < n; ++i)
      if (wanted.erase(records[i].frame)) chosen.push_back(i);
    if (!wanted.empty()) {
      throw InputError("--frames", "", "frame " + std::to_string(*wanted.begin()) + " is not in " +
                                           layout.FramesCsv().string());
    }
  }
  std::vector<int> selected;
  for (size_t j = 0; j < chosen.size(); j += options.every) selected.push_back(chosen[j]);
  const std::vector<double> fitness = ReadFrameFitness(layout.IntegrateReport(), n);
  std::vector<char> pose_ok(n, 1);
  nlohmann::json dropped = nlohmann::json::array();
  for (int i = 0; i < n; ++i) {
    if (!fitness.empty() && fitness[i] < options.min_fitness) pose_ok[i] = 0;
  }
  std::vector<int> to_label;
  for (int i : selected) {
    if (pose_ok[i]) {
      to_label.push_back(i);
      continue;
    }
    dropped.push_back({{"frame", records[i].frame},
                       {"reason", fitness[i] < 0 ? "not fused by integrate"
                                                 : "pose fitness " + FormatDouble(fitness[i]) +
                                                       " below " + FormatDouble(options.min_fitness)}});
  }
  result.frames_total = static_cast<int>(selected.size());
  result.frames_dropped = static_cast<int>(dropped.size());

  // 2. The label mesh.
  const auto t_geometry = Clock::now();
  Mesh scene_mesh = ReadMesh(layout.IntegratedMesh());
  if (scene_mesh.triangles.empty())
    throw InputError(layout.IntegratedMesh().string(), "", "expected a triangle mesh, got no triangles");
  if (!scene_mesh.HasNormals()) scene_mesh.ComputeVertexNormals();
  LabelMesh label_mesh = PlainLabelMesh(scene_mesh, annotations);
  scene_mesh = Mesh();
  if (options.remove_support) result.support_triangles = RemoveSupport(&label_mesh, annotations, options.support);
  std::unique_ptr<SceneFrames> frames;
  if (options.refine || options.depth_check_m > 0) {
    FrameLoadOptions load;
    load.confidence_threshold = options.fine.confidence_threshold;
    load.max_depth = options.fine.max_depth;
    frames = std::make_unique<SceneFrames>(scene, load);
  }
  if (options.refine && !annotations.boxes.empty()) {
    result.refine = RefineObjects(*frames, poses, pose_ok, annotations, options.fine,
                                  options.remove_support ? &options.support : nullptr, &label_mesh);
  }
  const FrameLabeler labeler(std::move(label_mesh), annotations);
  result.seconds_geometry = Since(t_geometry);

  // 3. Labels, one frame per task; files go into a staged folder.
  const auto t_labels = Clock::now();
  StagedDir staged(layout.LabelsDir(), options.overwrite);
  const LabelsLayout out(staged.path());
  for (const fs::path& dir : out.FrameDirs(!annotations.rectangles.empty())) CreateDirectories(dir);
  CreateDirectories(out.ObjectsDir());
  WriteObjectMeshes(out, labeler.label_mesh(), annotations);
  const PinholeCamera camera = intrinsics.color;
  Progress progress("label", static_cast<long long>(to_label.size()));
  std::atomic<long long> objects{0};
  std::atomic<long long> label_ns{0}, write_ns{0};
  tbb::parallel_for(
      tbb::blocked_range<size_t>(0, to_label.size(), 1), [&](const tbb::blocked_range<size_t>& range) {
        for (size_t j = range.begin(); j < range.end(); ++j) {
          const int i = to_label[j];
          std::unique_ptr<FrameLabeler::DepthCheck> check;
          if (options.depth_check_m > 0) {
            check = std::make_unique<FrameLabeler::DepthCheck>();
            check->depth_m = frames->LoadDepth(i);
            check->camera = frames->depth_camera();
            check->tolerance_m = options.depth_check_m;
          }
          const auto t0 = Clock::now();
          const FrameLabels labels = labeler.Label(camera, poses[i], check.get());
          const auto t1 = Clock::now();
          WriteFrameLabelFiles(out, FrameStem(records[i].frame), labels, annotations);
          label_ns += std::chrono::duration_cast<std::chrono::nanoseconds>(t1 - t0).count();
          write_ns += std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - t1).count();
          objects += static_cast<long long>(labels.boxes.size());
          progress.Advance();
        }
      });
  progress.Finish();
  WriteInstancesJson(out.InstancesJson(), annotations, metadata);
  result.frames_labelled = static_cast<int>(to_label.size());
  result.objects = objects;
  result.seconds_labels = Since(t_labels);
  result.seconds_label_frames = 1e-9 * static_cast<double>(label_ns);
  result.seconds_write_frames = 1e-9 * static_cast<double>(write_ns);
  nlohmann::json report = {
      {"version", 1},
      {"frames", {{"selected", result.frames_total}, {"labelled", result.frames_labelled},
                  {"dropped", result.frames_dropped}, {"dropped_frames", dropped}}},
      {"objects", result.objects},
      {"geometry", {{"support_removal", options.remove_support},
                    {"support_triangles_released", result.support_triangles},
                    {"refine", options.refine},
                    {"fine_voxel_size_m", options.fine.voxel_size},
                    {"boxes_refined", result.refine.boxes_refined},
                    {"coarse_triangles_replaced", result.refine.coarse_triangles_replaced},
                    {"fine_triangles", result.refine.fine_triangles}}},
      {"depth_check_m", options.depth_check_m},
      {"min_fitness", options.min_fitness},
      {"annotations", PathInScene(annotations_path, scene)},
      {"metadata", PathInScene(metadata_path, scene)},
      {"triangles", labeler.label_mesh().mesh.triangles.size()},
      {"image_size", {camera.width, camera.height}},
      {"seconds", {{"geometry", result.seconds_geometry},
                   {"labels", result.seconds_labels},
                   {"frames_per_second", result.seconds_labels > 0 ? result.frames_labelled / result.seconds_labels : 0.0},
                   {"thread_seconds_label", result.seconds_label_frames},
                   {"thread_seconds_write", result.seconds_write_frames}}}};
  WriteJsonFile(out.Report(), report);
  staged.Commit();
  return result;
}

}  // namespace scenelabel

#include "scenelabel/labels/label_scene.h"

#include <tbb/parallel_for.h>

#include <atomic>
#include <chrono>
#include <nlohmann/json.hpp>
#include <set>

#include "scenelabel/io/camera_intrinsics.h"
#include "scenelabel/io/json_util.h"
#include "scenelabel/io/ply_io.h"
#include "scenelabel/io/poses.h"
#include "scenelabel/io/reports.h"
#include "scenelabel/io/scene_layout.h"
#include "scenelabel/labels/frame_labeler.h"
#include "scenelabel/labels/label_files.h"
#include "scenelabel/recon/scene_frames.h"
#include "scenelabel/util/error.h"
#include "scenelabel/util/fault.h"
#include "scenelabel/util/fs.h"
#include "scenelabel/util/log.h"
#include "scenelabel/util/progress.h"
#include "scenelabel/util/text.h"

namespace scenelabel {
namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;
double Since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

// Every class used by an annotation must be in metadata.json.
void CheckClasses(const Annotations& a, const DatasetMetadata& metadata, const fs::path& path,
                  const fs::path& metadata_path) {
  std::string known;
  for (const ClassInfo& c : metadata.classes)
    known += (known.empty() ? "" : ", ") + std::to_string(c.class_id);
  auto check = [&](int class_id, const std::string& where) {
    if (metadata.Find(class_id)) return;
    throw InputError(path.string(), where,
                     "class_id " + std::to_string(class_id) + " is not in " +
                         metadata_path.string() + " (classes: " + (known.empty() ? "none" : known) +
                         ")");
  };
  for (size_t i = 0; i < a.boxes.size(); ++i)
    check(a.boxes[i].class_id, "bounding_boxes[" + std::to_string(i) + "]");
  for (size_t i = 0; i < a.keypoints.size(); ++i)
    check(a.keypoints[i].class_id, "keypoints[" + std::to_string(i) + "]");
  for (size_t i = 0; i < a.rectangles.size(); ++i)
    check(a.rectangles[i].class_id, "rectangles[" + std::to_string(i) + "]");
}

// A path as the report keeps it: relative to the scene when it lies inside it, so a dataset that is
// moved or copied still reads its own files.
std::string PathInScene(const fs::path& path, const fs::path& scene) {
  if (path.empty()) return "";
  const fs::path absolute = fs::absolute(path).lexically_normal();
  const fs::path relative = absolute.lexically_relative(fs::absolute(scene).lexically_normal());
  return !relative.empty() && *relative.begin() != ".." ? relative.generic_string()
                                                        : absolute.string();
}

// Everything `label` reads, checked before anything is written.
struct LabelInputs {
  std::vector<FrameRecord> records;
  CameraIntrinsics intrinsics;
  std::vector<Rigid3d> poses;  // world_from_camera, one per record
  fs::path annotations_path;
  Annotations annotations;
  fs::path metadata_path;  // empty when there is none
  DatasetMetadata metadata;
};

void RequireFile(const fs::path& path, const std::string& expected) {
  if (!fs::exists(path)) throw InputError(path.string(), "", expected);
}

Annotations ReadSceneAnnotations(const fs::path& path) {
  RequireFile(path, "expected the scene's annotations (draw boxes in `scenelabel studio`)");
  Annotations annotations = ReadAnnotations(path);
  if (annotations.boxes.empty() && annotations.keypoints.empty() &&
      annotations.rectangles.empty()) {
    throw InputError(
        path.string(), "",
        "expected at least one box, keypoint or rectangle; the scene is not annotated");
  }
  if (annotations.boxes.size() > 65535)
    throw InputError(path.string(), "bounding_boxes", "expected at most 65535 boxes");
  return annotations;
}

LabelInputs ReadLabelInputs(const fs::path& scene, const LabelOptions& options) {
  const SceneLayout layout(scene);
  LabelInputs in;
  RequireFile(layout.FramesCsv(), "expected an imported scene (run `scenelabel import`)");
  in.records = ReadFramesCsv(layout.FramesCsv());
  in.intrinsics = ReadCameraIntrinsics(layout.Intrinsics());
  RequireFile(layout.TrajectoryLog(), "expected the poses of `scenelabel integrate`; run it first");
  in.poses = ReadTrajectoryLog(layout.TrajectoryLog());
  if (in.poses.size() != in.records.size()) {
    throw InputError(layout.TrajectoryLog().string(), "",
                     "expected " + std::to_string(in.records.size()) + " poses (one per row of " +
                         layout.FramesCsv().string() + "), got " + std::to_string(in.poses.size()));
  }
  if (options.mesh.empty())
    RequireFile(layout.IntegratedMesh(),
                "expected the mesh of `scenelabel integrate`; run it first");
  else
    RequireFile(options.mesh, "expected a triangle mesh (PLY)");
  in.annotations_path = options.annotations.empty() ? layout.Annotations() : options.annotations;
  in.annotations = ReadSceneAnnotations(in.annotations_path);
  in.metadata_path = layout.FindMetadata();
  if (in.metadata_path.empty()) {
    LogWarning(scene.string() + ": no metadata.json beside the scene; class names stay empty");
  } else {
    in.metadata = ReadMetadata(in.metadata_path);
    CheckClasses(in.annotations, in.metadata, in.annotations_path, in.metadata_path);
  }
  return in;
}

// The frames to label (indices into the records) and those left out, with the reason.
struct FrameChoice {
  std::vector<int> selected;  // --frames, then --every
  std::vector<int> to_label;  // of those, the ones whose pose integrate confirmed
  std::vector<char> pose_ok;  // per record
  nlohmann::json dropped = nlohmann::json::array();
};

std::vector<int> SelectFrames(const std::vector<FrameRecord>& records, const LabelOptions& options,
                              const fs::path& frames_csv) {
  const int n = static_cast<int>(records.size());
  std::vector<int> chosen;
  std::set<int> wanted(options.frames.begin(), options.frames.end());
  for (int i = 0; i < n; ++i)
    if (options.frames.empty() || wanted.erase(records[i].frame)) chosen.push_back(i);
  if (!wanted.empty()) {
    throw InputError(
        "--frames", "",
        "frame " + std::to_string(*wanted.begin()) + " is not in " + frames_csv.string());
  }
  std::vector<int> selected;
  for (size_t j = 0; j < chosen.size(); j += options.every) selected.push_back(chosen[j]);
  return selected;
}

FrameChoice ChooseFrames(const SceneLayout& layout, const LabelInputs& in,
                         const LabelOptions& options) {
  FrameChoice choice;
  const int n = static_cast<int>(in.records.size());
  choice.selected = SelectFrames(in.records, options, layout.FramesCsv());
  const std::vector<double> fitness = ReadFrameFitness(layout.IntegrateReport(), n);
  choice.pose_ok.assign(n, 1);
  for (int i = 0; i < n; ++i)
    if (!fitness.empty() && fitness[i] < options.min_fitness) choice.pose_ok[i] = 0;
  for (int i : choice.selected) {
    if (choice.pose_ok[i]) {
      choice.to_label.push_back(i);
      continue;
    }
    choice.dropped.push_back(
        {{"frame", in.records[i].frame},
         {"reason", fitness[i] < 0 ? "not fused by integrate"
                                   : "pose fitness " + FormatDouble(fitness[i]) + " below " +
                                         FormatDouble(options.min_fitness)}});
  }
  return choice;
}

// The label mesh (object_geometry.h): plain ownership, support planes removed, boxes re-fused.
// `frames` is loaded when re-fusion or the depth check needs the depth frames.
std::unique_ptr<FrameLabeler> BuildLabeler(const fs::path& scene, const LabelInputs& in,
                                           const FrameChoice& choice, const LabelOptions& options,
                                           std::unique_ptr<SceneFrames>* frames,
                                           LabelResult* result) {
  const fs::path mesh_path =
      options.mesh.empty() ? SceneLayout(scene).IntegratedMesh() : options.mesh;
  Mesh scene_mesh = ReadMesh(mesh_path);
  if (scene_mesh.triangles.empty())
    throw InputError(mesh_path.string(), "", "expected a triangle mesh, got no triangles");
  if (!scene_mesh.HasNormals()) scene_mesh.ComputeVertexNormals();
  if (options.paper_rule) {
    auto labeler =
        std::make_unique<FrameLabeler>(PaperLabelMesh(scene_mesh, in.annotations), in.annotations);
    labeler->SetClipToBox(false);
    return labeler;
  }
  const bool surface = options.ownership == LabelOptions::Ownership::kSurface;
  LabelMesh label_mesh =
      surface ? SurfaceLabelMesh(scene_mesh, in.annotations,
                                 options.remove_support ? &options.support_surfaces : nullptr,
                                 options.reach, &result->support_triangles)
              : PlainLabelMesh(scene_mesh, in.annotations);
  scene_mesh = Mesh();
  if (options.remove_support && !surface)
    result->support_triangles = RemoveSupport(&label_mesh, in.annotations, options.support);
  if (options.refine || options.depth_check_m > 0 || options.colour_snap.band_px > 0) {
    FrameLoadOptions load;
    load.confidence_threshold = options.fine.confidence_threshold;
    load.max_depth = options.fine.max_depth;
    load.edge_filter = options.fine.edge_filter;
    *frames = std::make_unique<SceneFrames>(scene, load);
  }
  if (options.refine && !in.annotations.boxes.empty()) {
    result->refine =
        RefineObjects(**frames, in.poses, choice.pose_ok, in.annotations, options.fine,
                      options.remove_support ? &options.support : nullptr, surface, &label_mesh);
  }
  auto labeler = std::make_unique<FrameLabeler>(std::move(label_mesh), in.annotations);
  labeler->SetClipToBox(!surface);  // surface ownership may reach beyond the box
  return labeler;
}

// Labels the chosen frames in parallel, one frame per task, into `out`.
void LabelFrames(const LabelInputs& in, const FrameChoice& choice, const FrameLabeler& labeler,
                 const SceneFrames* frames, const LabelOptions& options, const LabelsLayout& out,
                 LabelResult* result) {
  Progress progress("label", static_cast<long long>(choice.to_label.size()));
  std::atomic<long long> objects{0}, label_ns{0}, colour_ns{0}, write_ns{0}, specks{0};
  const bool snap = options.colour_snap.band_px > 0 && frames && frames->has_color();
  const bool drop_specks = !options.paper_rule && options.specks.min_pixels > 0;
  auto nanoseconds = [](Clock::duration d) {
    return std::chrono::duration_cast<std::chrono::nanoseconds>(d).count();
  };
  tbb::parallel_for(size_t{0}, choice.to_label.size(), [&](size_t j) {
    const int i = choice.to_label[j];
    std::unique_ptr<FrameLabeler::DepthCheck> check;
    if (options.depth_check_m > 0) {
      check = std::make_unique<FrameLabeler::DepthCheck>();
      check->depth_m = frames->LoadDepth(i);
      check->camera = frames->depth_camera();
      check->tolerance_m = options.depth_check_m;
    }
    const auto t0 = Clock::now();
    FrameLabels labels = labeler.Label(in.intrinsics.color, in.poses[i], check.get());
    const auto t_rendered = Clock::now();
    if (snap) SnapToColour(frames->LoadColor(i, 1), options.colour_snap, &labels);
    const auto t_snapped = Clock::now();
    if (drop_specks) specks += DropSpecks(options.specks, &labels);
    const auto t1 = Clock::now();
    WriteFrameLabelFiles(out, FrameStem(in.records[i].frame), labels, in.annotations);
    KillPoint("label.frame-written");
    label_ns += nanoseconds(t_rendered - t0) + nanoseconds(t1 - t_snapped);
    colour_ns += nanoseconds(t_snapped - t_rendered);
    write_ns += nanoseconds(Clock::now() - t1);
    objects += static_cast<long long>(labels.boxes.size());
    progress.Advance();
  });
  progress.Finish();
  result->objects = objects;
  result->seconds_label_frames = 1e-9 * static_cast<double>(label_ns);
  result->seconds_write_frames = 1e-9 * static_cast<double>(write_ns);
  result->seconds_colour_frames = 1e-9 * static_cast<double>(colour_ns);
  result->colour_snapped = snap;
  result->speck_pixels = specks;
}

nlohmann::json LabelReport(const fs::path& scene, const LabelInputs& in, const FrameChoice& choice,
                           const FrameLabeler& labeler, const LabelOptions& options,
                           const LabelResult& result) {
  const PinholeCamera& camera = in.intrinsics.color;
  return {
      {"version", 1},
      {"frames",
       {{"selected", result.frames_total},
        {"labelled", result.frames_labelled},
        {"dropped", result.frames_dropped},
        {"dropped_frames", choice.dropped}}},
      {"objects", result.objects},
      {"geometry",
       {{"paper_rule", options.paper_rule},
        {"ownership", options.ownership == LabelOptions::Ownership::kSurface ? "surface" : "box"},
        {"mesh",
         options.mesh.empty() ? std::string("scene/integrated.ply") : options.mesh.string()},
        {"support_removal", options.remove_support},
        {"support_triangles_released", result.support_triangles},
        {"segment_inside_fraction",
         options.ownership == LabelOptions::Ownership::kSurface && !options.paper_rule
             ? options.reach.segment_inside_fraction
             : 0.0},
        {"segment_level", options.reach.segment_level},
        {"refine", options.refine},
        {"fine_voxel_size_m", options.fine.voxel_size},
        {"fine_edge_filter", EdgeFilterName(options.fine.edge_filter)},
        {"boxes_refined", result.refine.boxes_refined},
        {"coarse_triangles_replaced", result.refine.coarse_triangles_replaced},
        {"fine_triangles", result.refine.fine_triangles},
        {"fine_max_cells", options.fine.max_cells},
        {"fine_voxel_size_m_per_box", result.refine.voxel_sizes}}},
      {"depth_check_m", options.depth_check_m},
      {"colour_snap",
       {{"band_px", options.colour_snap.band_px},
        {"radius_px", options.colour_snap.radius_px},
        {"min_contrast", options.colour_snap.min_contrast},
        {"between_objects", options.colour_snap.between_objects},
        {"applied", result.colour_snapped}}},
      {"specks",
       {{"min_pixels", options.paper_rule ? 0 : options.specks.min_pixels},
        {"min_fraction", options.specks.min_fraction},
        {"pixels_changed", result.speck_pixels}}},
      {"min_fitness", options.min_fitness},
      {"annotations", PathInScene(in.annotations_path, scene)},
      {"metadata", PathInScene(in.metadata_path, scene)},
      {"triangles", labeler.label_mesh().mesh.triangles.size()},
      {"image_size", {camera.width, camera.height}},
      {"seconds",
       {{"geometry", result.seconds_geometry},
        {"labels", result.seconds_labels},
        {"frames_per_second",
         result.seconds_labels > 0 ? result.frames_labelled / result.seconds_labels : 0.0},
        {"thread_seconds_label", result.seconds_label_frames},
        {"thread_seconds_colour", result.seconds_colour_frames},
        {"thread_seconds_write", result.seconds_write_frames}}}};
}

}  // namespace

void LabelOptions::Validate() const {
  if (every < 1) throw OptionError("every", "an integer >= 1");
  if (!(min_fitness >= 0 && min_fitness <= 1)) throw OptionError("min_fitness", "a number in 0..1");
  if (!(depth_check_m >= 0 && depth_check_m < 10))
    throw OptionError("depth_check_m", "metres in [0, 10)");
  if (paper_rule && depth_check_m > 0)
    throw OptionError("depth_check_m", "0 with the paper's rule (it has no depth check)");
  ValidateNested("support", [this] { support.Validate(); });
  ValidateNested("support_surfaces", [this] { support_surfaces.Validate(); });
  ValidateNested("reach", [this] { reach.Validate(); });
  ValidateNested("fine", [this] { fine.Validate(); });
  ValidateNested("colour_snap", [this] { colour_snap.Validate(); });
  ValidateNested("specks", [this] { specks.Validate(); });
}

LabelResult LabelScene(const fs::path& scene, const LabelOptions& options) {
  options.Validate();
  const SceneLayout layout(scene);
  LabelResult result;
  const LabelInputs in = ReadLabelInputs(scene, options);
  const FrameChoice choice = ChooseFrames(layout, in, options);
  result.frames_total = static_cast<int>(choice.selected.size());
  result.frames_dropped = static_cast<int>(choice.dropped.size());

  const auto t_geometry = Clock::now();
  std::unique_ptr<SceneFrames> frames;
  const std::unique_ptr<FrameLabeler> labeler =
      BuildLabeler(scene, in, choice, options, &frames, &result);
  result.seconds_geometry = Since(t_geometry);

  // Everything goes into a staged folder, renamed over labels/ at the end.
  const auto t_labels = Clock::now();
  StagedDir staged(layout.LabelsDir(), options.overwrite);
  const LabelsLayout out(staged.path());
  for (const fs::path& dir : out.FrameDirs(!in.annotations.rectangles.empty()))
    CreateDirectories(dir);
  CreateDirectories(out.ObjectsDir());
  WriteObjectMeshes(out, labeler->label_mesh(), in.annotations);
  LabelFrames(in, choice, *labeler, frames.get(), options, out, &result);
  WriteInstancesJson(out.InstancesJson(), in.annotations, in.metadata);
  result.frames_labelled = static_cast<int>(choice.to_label.size());
  result.seconds_labels = Since(t_labels);
  WriteJsonFile(out.Report(), LabelReport(scene, in, choice, *labeler, options, result));
  staged.Commit();
  return result;
}

}  // namespace scenelabel

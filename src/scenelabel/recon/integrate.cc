#include "scenelabel/recon/integrate.h"

#include <tbb/parallel_pipeline.h>

#include <chrono>
#include <nlohmann/json.hpp>

#include "scenelabel/io/ply_io.h"
#include "scenelabel/io/poses.h"
#include "scenelabel/recon/mesh_clean.h"
#include "scenelabel/util/error.h"
#include "scenelabel/util/fault.h"
#include "scenelabel/util/fs.h"
#include "scenelabel/util/log.h"
#include "scenelabel/util/progress.h"

namespace scenelabel {
namespace fs = std::filesystem;

void IntegrateOptions::Validate() const {
  tsdf.Validate();
  if (!(min_weight >= 1.0f)) throw InputError("--min-weight", "", "expected a number >= 1");
  if (fuse_every < 1) throw InputError("--fuse-every", "", "expected an integer >= 1");
  if (frames.confidence_threshold < 0 || frames.confidence_threshold > 2)
    throw InputError("--confidence", "", "expected 0, 1 or 2");
  if (!(mapping.keyframe_translation_m > 0))
    throw InputError("--keyframe-distance", "", "expected metres > 0");
}

namespace {

using Clock = std::chrono::steady_clock;
double Since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

struct Loaded {
  int index = -1;
  cv::Mat depth;
  cv::Mat color;
  AlignmentStats stats;
  bool scored = false;
};

}  // namespace

IntegrateResult IntegrateScene(const fs::path& scene, const IntegrateOptions& options) {
  options.Validate();
  const auto t_start = Clock::now();
  FrameLoadOptions load_options = options.frames;
  load_options.min_depth = options.tsdf.min_depth;
  load_options.max_depth = options.tsdf.max_depth;
  MappingOptions mapping_options = options.mapping;
  mapping_options.registration.min_depth = options.tsdf.min_depth;
  mapping_options.registration.max_depth = options.tsdf.max_depth;
  const SceneFrames frames(scene, load_options);
  const int n = frames.size();
  LogInfo(scene.string() + ": " + std::to_string(n) + " frames, " +
          (frames.has_color() ? "colour" : "depth only") + ", poses from " +
          PoseSourceName(frames.info().pose_source));

  // 1. Poses.
  const auto t_poses = Clock::now();
  MappingResult mapping = EstimatePoses(frames, mapping_options);
  const double seconds_poses = Since(t_poses);
  LogInfo("poses: " + std::string(PoseModeName(mapping.mode)) + ", " +
          std::to_string(mapping.keyframes.size()) + " keyframes, " +
          std::to_string(mapping.loops_accepted) + " loop closures accepted, " +
          std::to_string(mapping.loops_rejected) + " rejected");

  for (int i = 0; i < n; ++i) {
    if (!mapping.dropped_reason[i].empty()) {
      LogWarning(frames.layout().DepthPath(frames.stem(i)).string() + ": " +
                 mapping.dropped_reason[i] + ", frame skipped");
    }
  }

  // 2. Fusion, with a depth check of every frame against its nearest keyframe.
  const auto t_fusion = Clock::now();
  TsdfVolume volume(options.tsdf);
  const int reduction =
      frames.has_color() ? frames.ColorReductionFor(2 * frames.depth_camera().width) : 1;
  const PinholeCamera color_camera =
      frames.has_color() ? frames.ColorCamera(reduction) : PinholeCamera();
  std::vector<AlignmentStats> per_frame(n);
  std::vector<bool> scored(n, false);
  std::vector<std::string> dropped = mapping.dropped_reason;
  std::vector<int> nearest_kf(n, -1);
  {
    // Keyframe positions in the keyframe list, nearest by frame number (other than itself).
    const std::vector<int>& kfs = mapping.keyframes;
    for (int i = 0; i < n; ++i) {
      int best = -1;
      for (int k = 0; k < static_cast<int>(kfs.size()); ++k) {
        if (kfs[k] == i) continue;
        if (best < 0 || std::abs(kfs[k] - i) < std::abs(kfs[best] - i)) best = k;
      }
      nearest_kf[i] = best;
    }
  }
  int fused = 0;
  int next = 0;
  Progress progress("fuse", (n + options.fuse_every - 1) / options.fuse_every);
  tbb::parallel_pipeline(
      6,
      tbb::make_filter<void,
                       int>(tbb::filter_mode::serial_in_order, [&](tbb::flow_control& fc) -> int {
        if (next >= n) {
          fc.stop();
          return -1;
        }
        const int i = next;
        next += options.fuse_every;
        return i;
      }) & tbb::make_filter<int, Loaded>(tbb::filter_mode::parallel, [&](int i) {
        Loaded l;
        l.index = i;
        if (!dropped[i].empty()) return l;
        l.depth = frames.LoadDepth(i);
        if (cv::countNonZero(l.depth > 0) < 0.01 * l.depth.total()) {
          l.depth.release();
          return l;
        }
        l.color = frames.LoadColor(i, reduction);
        if (nearest_kf[i] >= 0 && !mapping.keyframe_frames.empty()) {
          const int k = nearest_kf[i];
          const RgbdFrame working = frames.ToWorking(l.depth, cv::Mat());
          const Rigid3d kf_from_frame = mapping.world_from_camera[mapping.keyframes[k]].Inverse() *
                                        mapping.world_from_camera[i];
          l.stats = MeasureAlignment(working, mapping.keyframe_frames[k], kf_from_frame,
                                     mapping_options.registration.inlier_distance, 4);
          l.scored = true;
        }
        return l;
      }) & tbb::make_filter<Loaded, void>(tbb::filter_mode::serial_in_order, [&](const Loaded& l) {
        if (l.index < 0) return;
        if (dropped[l.index].empty() && l.depth.empty()) {
          dropped[l.index] = "depth empty";
          LogWarning(frames.layout().DepthPath(frames.stem(l.index)).string() +
                     ": no valid depth, frame skipped");
        }
        if (!l.depth.empty()) {
          volume.Integrate(l.depth, frames.depth_camera(), l.color, color_camera,
                           mapping.world_from_camera[l.index]);
          ++fused;
        }
        per_frame[l.index] = l.stats;
        scored[l.index] = l.scored;
        progress.Advance();
      }));
  progress.Finish();
  const double seconds_fusion = Since(t_fusion);
  if (fused == 0) {
    throw InputError(frames.layout().DepthDir().string(), "",
                     "expected frames with valid depth, found none");
  }

  // 3. Mesh.
  const auto t_mesh = Clock::now();
  Mesh mesh = volume.ExtractMesh(options.min_weight);
  if (!frames.has_color()) mesh.colors.clear();  // depth-only: no black vertex colours
  const MeshCleanStats clean = RemoveSmallComponents(&mesh, options.min_component_triangles);
  const double seconds_mesh = Since(t_mesh);
  if (mesh.triangles.empty()) {
    throw InputError(scene.string(), "",
                     "fusion produced an empty mesh (is the depth valid and --max-depth large "
                     "enough?)");
  }

  // 4. Outputs, staged together.
  const auto t_write = Clock::now();
  KillPoint("integrate.fused");
  StagedDir staged(frames.layout().SceneDir(), /*overwrite=*/true);
  const ReconLayout out(staged.path());
  WriteTrajectoryLog(out.TrajectoryLog(), mapping.world_from_camera);
  WriteMesh(out.IntegratedMesh(), mesh);
  if (options.write_cloud) {
    PointCloud cloud;
    cloud.points = mesh.vertices;
    cloud.normals = mesh.normals;
    cloud.colors = mesh.colors;
    WritePointCloud(out.Cloud(), cloud);
  }
  int num_dropped = 0;
  nlohmann::json dropped_json = nlohmann::json::array();
  for (int i = 0; i < n; ++i) {
    if (dropped[i].empty()) continue;
    ++num_dropped;
    dropped_json.push_back({{"frame", frames.records()[i].frame}, {"reason", dropped[i]}});
  }
  nlohmann::json per_frame_json = nlohmann::json::array();
  std::vector<bool> is_kf(n, false);
  for (int k : mapping.keyframes) is_kf[k] = true;
  for (int i = 0; i < n; ++i) {
    nlohmann::json f = {
        {"frame", frames.records()[i].frame}, {"keyframe", is_kf[i]}, {"used", dropped[i].empty()}};
    if (scored[i]) {
      f["fitness"] = per_frame[i].fitness;
      f["rmse_m"] = per_frame[i].rmse;
      f["overlap"] = per_frame[i].overlap;
    }
    per_frame_json.push_back(f);
  }
  nlohmann::json edges = nlohmann::json::array();
  for (const MappingEdge& e : mapping.edges) {
    nlohmann::json j = {{"source", frames.records()[e.source_frame].frame},
                        {"target", frames.records()[e.target_frame].frame},
                        {"kind", e.kind},
                        {"accepted", e.accepted},
                        {"fitness", e.fitness},
                        {"overlap", e.overlap},
                        {"rmse_m", e.rmse},
                        {"chi2", e.chi2}};
    if (!e.reason.empty()) j["reason"] = e.reason;
    edges.push_back(j);
  }
  nlohmann::json keyframes = nlohmann::json::array();
  for (int k : mapping.keyframes) keyframes.push_back(frames.records()[k].frame);
  const double seconds_write_partial = Since(t_write);
  nlohmann::json report = {
      {"version", 1},
      {"frames",
       {{"total", n},
        {"fused", fused},
        {"dropped", num_dropped},
        {"dropped_frames", dropped_json}}},
      {"poses",
       {{"mode", PoseModeName(mapping.mode)},
        {"input", PoseSourceName(frames.info().pose_source)},
        {"refined", mapping.mode != PoseMode::kKeep},
        {"registration",
         mapping.mode == PoseMode::kKeep ? "none" : RegistrationMethodName(mapping.method)},
        {"keyframes", keyframes},
        {"loop_closures",
         {{"accepted", mapping.loops_accepted}, {"rejected", mapping.loops_rejected}}},
        {"max_correction_m", mapping.max_correction_m},
        {"edges", edges}}},
      {"fusion",
       {{"voxel_size_m", options.tsdf.voxel_size},
        {"truncation_m", options.tsdf.voxel_size * options.tsdf.truncation_voxels},
        {"max_depth_m", options.tsdf.max_depth},
        {"min_weight", options.min_weight},
        {"confidence_threshold",
         frames.has_confidence() ? options.frames.confidence_threshold : -1},
        {"color_size", {color_camera.width, color_camera.height}},
        {"blocks", volume.num_blocks()},
        {"memory_mb", volume.MemoryBytes() / 1e6}}},
      {"mesh",
       {{"vertices", mesh.vertices.size()},
        {"triangles", mesh.triangles.size()},
        {"components", clean.components - clean.removed_components},
        {"removed_small_components", clean.removed_components},
        {"removed_triangles", clean.removed_triangles}}},
      {"per_frame", per_frame_json},
      {"seconds",
       {{"load", mapping.seconds_load},
        {"tracking", mapping.seconds_tracking},
        {"registration", mapping.seconds_registration},
        {"pose_graph", mapping.seconds_graph},
        {"poses", seconds_poses},
        {"fusion", seconds_fusion},
        {"mesh", seconds_mesh},
        {"write", seconds_write_partial},
        {"total", Since(t_start)}}}};
  WriteFileAtomic(out.Report(), report.dump(2) + "\n");
  staged.Commit();

  IntegrateResult result;
  result.frames = n;
  result.fused = fused;
  result.dropped = num_dropped;
  result.keyframes = static_cast<int>(mapping.keyframes.size());
  result.loops_accepted = mapping.loops_accepted;
  result.loops_rejected = mapping.loops_rejected;
  result.vertices = mesh.vertices.size();
  result.triangles = mesh.triangles.size();
  result.seconds = Since(t_start);
  result.mode = PoseModeName(mapping.mode);
  return result;
}

}  // namespace scenelabel

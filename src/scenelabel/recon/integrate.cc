#include "scenelabel/recon/integrate.h"

#include <tbb/parallel_pipeline.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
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
  ValidateNested("tsdf", [this] { tsdf.Validate(); });
  ValidateNested("frames", [this] { frames.Validate(); });
  ValidateNested("mapping", [this] { mapping.Validate(); });
  if (!(min_weight >= 1.0f)) throw OptionError("min_weight", "a number >= 1");
  if (fuse_every < 1) throw OptionError("fuse_every", "an integer >= 1");
}

namespace {
// VoxelSizeForDepth's rule, also written into the report.
constexpr double kVoxelDepthFraction = 0.005;
constexpr double kVoxelDepthPixels = 2.0;
}  // namespace

double VoxelSizeForDepth(double median_depth_m, double depth_focal_px) {
  double size = kVoxelDepthFraction * median_depth_m;
  if (depth_focal_px > 0)
    size = std::min(size, kVoxelDepthPixels * median_depth_m / depth_focal_px);
  return std::clamp(size, 0.003, 0.01);
}

double MedianSceneDepth(const SceneFrames& frames, int max_frames) {
  const int n = frames.size();
  const int m = std::min(n, std::max(1, max_frames));
  std::vector<float> depths;
  for (int k = 0; k < m; ++k) {
    const int i = m == 1 ? 0 : static_cast<int>(std::lround(k * (n - 1.0) / (m - 1.0)));
    const cv::Mat depth = frames.LoadDepth(i);
    for (int row = 0; row < depth.rows; row += 4) {
      const float* d = depth.ptr<float>(row);
      for (int col = 0; col < depth.cols; col += 4)
        if (d[col] > 0.0f) depths.push_back(d[col]);
    }
  }
  if (depths.empty()) return 0.0;
  const auto mid = depths.begin() + static_cast<std::ptrdiff_t>(depths.size() / 2);
  std::nth_element(depths.begin(), mid, depths.end());
  return *mid;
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

// What fusion did per frame, and the volume it filled.
struct Fusion {
  std::vector<AlignmentStats> per_frame;  // the frame's depth against its nearest keyframe
  std::vector<bool> scored;
  std::vector<std::string> dropped;  // why a frame was not fused; empty when it was
  PinholeCamera color_camera;
  int fused = 0;
  double seconds = 0.0;
};

// Per frame, the position in the keyframe list of the nearest keyframe by frame number (other
// than itself), -1 when there is none.
std::vector<int> NearestKeyframes(const std::vector<int>& kfs, int n) {
  std::vector<int> nearest(n, -1);
  for (int i = 0; i < n; ++i) {
    int best = -1;
    for (int k = 0; k < static_cast<int>(kfs.size()); ++k) {
      if (kfs[k] == i) continue;
      if (best < 0 || std::abs(kfs[k] - i) < std::abs(kfs[best] - i)) best = k;
    }
    nearest[i] = best;
  }
  return nearest;
}

MappingResult EstimateScenePoses(const SceneFrames& frames, const MappingOptions& options,
                                 double* seconds) {
  const auto t_poses = Clock::now();
  MappingResult mapping = EstimatePoses(frames, options);
  *seconds = Since(t_poses);
  LogInfo("poses: " + std::string(PoseModeName(mapping.mode)) + ", " +
          std::to_string(mapping.keyframes.size()) + " keyframes, " +
          std::to_string(mapping.loops_accepted) + " loop closures accepted, " +
          std::to_string(mapping.loops_rejected) + " rejected");
  for (int i = 0; i < frames.size(); ++i) {
    if (!mapping.dropped_reason[i].empty()) {
      LogWarning(frames.layout().DepthPath(frames.stem(i)).string() + ": " +
                 mapping.dropped_reason[i] + ", frame skipped");
    }
  }
  return mapping;
}

// One frame, loaded for fusion (in parallel): its depth, colour and its alignment score against
// the nearest keyframe. An empty depth marks a frame to skip.
Loaded LoadForFusion(const SceneFrames& frames, const MappingResult& mapping,
                     const MappingOptions& mapping_options, const std::vector<int>& nearest_kf,
                     const std::vector<std::string>& dropped, int reduction, int i) {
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
    const Rigid3d kf_from_frame =
        mapping.world_from_camera[mapping.keyframes[k]].Inverse() * mapping.world_from_camera[i];
    l.stats = MeasureAlignment(working, mapping.keyframe_frames[k], kf_from_frame,
                               mapping_options.registration.inlier_distance, 4);
    l.scored = true;
  }
  return l;
}

// All frames stream through a TBB pipeline (parallel decode and scoring) into the volume.
Fusion FuseFrames(const SceneFrames& frames, const MappingResult& mapping,
                  const IntegrateOptions& options, const MappingOptions& mapping_options,
                  TsdfVolume* volume) {
  const auto t_fusion = Clock::now();
  const int n = frames.size();
  Fusion fusion;
  const int reduction =
      frames.has_color() ? frames.ColorReductionFor(2 * frames.depth_camera().width) : 1;
  fusion.color_camera = frames.has_color() ? frames.ColorCamera(reduction) : PinholeCamera();
  fusion.per_frame.resize(n);
  fusion.scored.assign(n, false);
  fusion.dropped = mapping.dropped_reason;
  const std::vector<int> nearest_kf = NearestKeyframes(mapping.keyframes, n);
  int next = 0;
  Progress progress("fuse", (n + options.fuse_every - 1) / options.fuse_every);
  auto source = [&](tbb::flow_control& fc) -> int {
    if (next >= n) {
      fc.stop();
      return -1;
    }
    const int i = next;
    next += options.fuse_every;
    return i;
  };
  auto load = [&](int i) {
    return LoadForFusion(frames, mapping, mapping_options, nearest_kf, fusion.dropped, reduction,
                         i);
  };
  auto fuse = [&](const Loaded& l) {
    if (l.index < 0) return;
    if (fusion.dropped[l.index].empty() && l.depth.empty()) {
      fusion.dropped[l.index] = "depth empty";
      LogWarning(frames.layout().DepthPath(frames.stem(l.index)).string() +
                 ": no valid depth, frame skipped");
    }
    if (!l.depth.empty()) {
      volume->Integrate(l.depth, frames.depth_camera(), l.color, fusion.color_camera,
                        mapping.world_from_camera[l.index]);
      ++fusion.fused;
    }
    fusion.per_frame[l.index] = l.stats;
    fusion.scored[l.index] = l.scored;
    progress.Advance();
  };
  tbb::parallel_pipeline(
      6, tbb::make_filter<void, int>(tbb::filter_mode::serial_in_order, source) &
             tbb::make_filter<int, Loaded>(tbb::filter_mode::parallel, load) &
             tbb::make_filter<Loaded, void>(tbb::filter_mode::serial_in_order, fuse));
  progress.Finish();
  fusion.seconds = Since(t_fusion);
  if (fusion.fused == 0) {
    throw InputError(frames.layout().DepthDir().string(), "",
                     "expected frames with valid depth, found none");
  }
  return fusion;
}

// Marching cubes over the observed voxels, then the small disconnected floaters removed.
Mesh ExtractSceneMesh(const fs::path& scene, const SceneFrames& frames, const TsdfVolume& volume,
                      const IntegrateOptions& options, MeshCleanStats* clean, double* seconds) {
  const auto t_mesh = Clock::now();
  // A scene of fewer frames than min_weight (a single SUN RGB-D view) meshes what all saw.
  Mesh mesh = volume.ExtractMesh(std::min(options.min_weight, static_cast<float>(frames.size())));
  if (!frames.has_color()) mesh.colors.clear();  // depth-only: no black vertex colours
  *clean = RemoveSmallComponents(&mesh, options.min_component_triangles);
  *seconds = Since(t_mesh);
  if (mesh.triangles.empty()) {
    throw InputError(scene.string(), "",
                     "fusion produced an empty mesh (is the depth valid and --max-depth large "
                     "enough?)");
  }
  return mesh;
}

nlohmann::json FramesReport(const SceneFrames& frames, const Fusion& fusion, int* num_dropped) {
  const int n = frames.size();
  nlohmann::json dropped_json = nlohmann::json::array();
  *num_dropped = 0;
  for (int i = 0; i < n; ++i) {
    if (fusion.dropped[i].empty()) continue;
    ++*num_dropped;
    dropped_json.push_back({{"frame", frames.records()[i].frame}, {"reason", fusion.dropped[i]}});
  }
  return {{"total", n},
          {"fused", fusion.fused},
          {"dropped", *num_dropped},
          {"dropped_frames", dropped_json}};
}

nlohmann::json PerFrameReport(const SceneFrames& frames, const MappingResult& mapping,
                              const Fusion& fusion) {
  const int n = frames.size();
  nlohmann::json per_frame = nlohmann::json::array();
  std::vector<bool> is_kf(n, false);
  for (int k : mapping.keyframes) is_kf[k] = true;
  for (int i = 0; i < n; ++i) {
    nlohmann::json f = {{"frame", frames.records()[i].frame},
                        {"keyframe", is_kf[i]},
                        {"used", fusion.dropped[i].empty()}};
    if (fusion.scored[i]) {
      f["fitness"] = fusion.per_frame[i].fitness;
      f["rmse_m"] = fusion.per_frame[i].rmse;
      f["overlap"] = fusion.per_frame[i].overlap;
    }
    per_frame.push_back(f);
  }
  return per_frame;
}

nlohmann::json PosesReport(const SceneFrames& frames, const MappingResult& mapping) {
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
  return {{"mode", PoseModeName(mapping.mode)},
          {"input", PoseSourceName(frames.info().pose_source)},
          {"refined", mapping.mode != PoseMode::kKeep},
          {"registration",
           mapping.mode == PoseMode::kKeep ? "none" : RegistrationMethodName(mapping.method)},
          {"keyframes", keyframes},
          {"loop_closures",
           {{"accepted", mapping.loops_accepted}, {"rejected", mapping.loops_rejected}}},
          {"max_correction_m", mapping.max_correction_m},
          {"edges", edges}};
}

nlohmann::json FusionReport(const SceneFrames& frames, const IntegrateOptions& options,
                            const Fusion& fusion, const TsdfVolume& volume, double median_depth) {
  nlohmann::json voxel_source = "given";
  if (options.voxel_size_from_depth)
    voxel_source = {{"median_depth_m", median_depth},
                    {"fraction", kVoxelDepthFraction},
                    {"depth_pixels", kVoxelDepthPixels},
                    {"depth_focal_px", frames.depth_camera().fx}};
  return {
      {"voxel_size_m", options.tsdf.voxel_size},
      {"voxel_size_from", voxel_source},
      {"edge_filter", EdgeFilterName(options.frames.edge_filter)},
      {"truncation_m", options.tsdf.voxel_size * options.tsdf.truncation_voxels},
      {"behind_m", options.tsdf.voxel_size * options.tsdf.BehindVoxels()},
      {"max_depth_m", options.tsdf.max_depth},
      {"min_weight", options.min_weight},
      {"confidence_threshold", frames.has_confidence() ? options.frames.confidence_threshold : -1},
      {"color_size", {fusion.color_camera.width, fusion.color_camera.height}},
      {"blocks", volume.num_blocks()},
      {"memory_mb", volume.MemoryBytes() / 1e6}};
}

nlohmann::json MeshReport(const Mesh& mesh, const MeshCleanStats& clean) {
  return {{"vertices", mesh.vertices.size()},
          {"triangles", mesh.triangles.size()},
          {"components", clean.components - clean.removed_components},
          {"removed_small_components", clean.removed_components},
          {"removed_triangles", clean.removed_triangles}};
}

// trajectory.log, integrated.ply, cloud.ply, staged in `out`.
void WriteReconOutputs(const ReconLayout& out, const MappingResult& mapping, const Mesh& mesh,
                       bool write_cloud) {
  WriteTrajectoryLog(out.TrajectoryLog(), mapping.world_from_camera);
  WriteMesh(out.IntegratedMesh(), mesh);
  if (write_cloud) {
    PointCloud cloud;
    cloud.points = mesh.vertices;
    cloud.normals = mesh.normals;
    cloud.colors = mesh.colors;
    WritePointCloud(out.Cloud(), cloud);
  }
}

}  // namespace

IntegrateResult IntegrateScene(const fs::path& scene, const IntegrateOptions& given) {
  given.Validate();
  IntegrateOptions options = given;
  const auto t_start = Clock::now();
  FrameLoadOptions load_options = options.frames;
  load_options.min_depth = options.tsdf.min_depth;
  load_options.max_depth = options.tsdf.max_depth;
  MappingOptions mapping_options = options.mapping;
  mapping_options.registration.min_depth = options.tsdf.min_depth;
  mapping_options.registration.max_depth = options.tsdf.max_depth;
  const SceneFrames frames(scene, load_options);
  LogInfo(scene.string() + ": " + std::to_string(frames.size()) + " frames, " +
          (frames.has_color() ? "colour" : "depth only") + ", poses from " +
          PoseSourceName(frames.info().pose_source));

  double median_depth = 0.0;
  if (options.voxel_size_from_depth) {
    median_depth = MedianSceneDepth(frames);
    if (median_depth > 0.0)
      options.tsdf.voxel_size = VoxelSizeForDepth(median_depth, frames.depth_camera().fx);
    char line[160];
    std::snprintf(line, sizeof(line), "%s: voxel size %.1f mm from the median depth %.2f m",
                  scene.string().c_str(), options.tsdf.voxel_size * 1000, median_depth);
    LogInfo(line);
  }

  double seconds_poses = 0, seconds_mesh = 0;
  const MappingResult mapping = EstimateScenePoses(frames, mapping_options, &seconds_poses);
  TsdfVolume volume(options.tsdf);
  const Fusion fusion = FuseFrames(frames, mapping, options, mapping_options, &volume);
  MeshCleanStats clean;
  const Mesh mesh = ExtractSceneMesh(scene, frames, volume, options, &clean, &seconds_mesh);

  // The outputs, staged together and renamed over scene/.
  const auto t_write = Clock::now();
  KillPoint("integrate.fused");
  StagedDir staged(frames.layout().SceneDir(), /*overwrite=*/true);
  const ReconLayout out(staged.path());
  WriteReconOutputs(out, mapping, mesh, options.write_cloud);
  int num_dropped = 0;
  const nlohmann::json report = {
      {"version", 1},
      {"frames", FramesReport(frames, fusion, &num_dropped)},
      {"poses", PosesReport(frames, mapping)},
      {"fusion", FusionReport(frames, options, fusion, volume, median_depth)},
      {"mesh", MeshReport(mesh, clean)},
      {"per_frame", PerFrameReport(frames, mapping, fusion)},
      {"seconds",
       {{"load", mapping.seconds_load},
        {"tracking", mapping.seconds_tracking},
        {"registration", mapping.seconds_registration},
        {"pose_graph", mapping.seconds_graph},
        {"poses", seconds_poses},
        {"fusion", fusion.seconds},
        {"mesh", seconds_mesh},
        {"write", Since(t_write)},
        {"total", Since(t_start)}}}};
  WriteFileAtomic(out.Report(), report.dump(2) + "\n");
  staged.Commit();

  IntegrateResult result;
  result.frames = frames.size();
  result.fused = fusion.fused;
  result.dropped = num_dropped;
  result.keyframes = static_cast<int>(mapping.keyframes.size());
  result.loops_accepted = mapping.loops_accepted;
  result.loops_rejected = mapping.loops_rejected;
  result.vertices = mesh.vertices.size();
  result.triangles = mesh.triangles.size();
  result.seconds = Since(t_start);
  result.mode = PoseModeName(mapping.mode);
  result.voxel_size = options.tsdf.voxel_size;
  return result;
}

}  // namespace scenelabel

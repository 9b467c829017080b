#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "scenelabel/cli/commands.h"
#include "scenelabel/io/scene_layout.h"
#include "scenelabel/recon/integrate.h"
#include "scenelabel/util/error.h"
#include "scenelabel/util/log.h"

namespace scenelabel::cli {
namespace fs = std::filesystem;

namespace {

// The TSDF's own options: truncation, the band behind the surface, the depth range.
void AddFusionOptions(CLI::App* cmd, TsdfOptions* tsdf) {
  cmd->add_option("--truncation", tsdf->truncation_voxels, "TSDF truncation, voxels")
      ->capture_default_str();
  cmd->add_option("--behind", tsdf->behind_voxels,
                  "How far behind the surface a depth pixel updates the TSDF, voxels (0: the "
                  "truncation)")
      ->capture_default_str();
  cmd->add_option("--max-depth", tsdf->max_depth, "Ignore depth beyond this, metres")
      ->capture_default_str();
  cmd->add_option("--min-depth", tsdf->min_depth, "Ignore depth nearer than this, metres")
      ->capture_default_str();
}

// How the poses are estimated: registration, loop closures, keyframes, the odometry's jumps.
void AddMappingOptions(CLI::App* cmd, MappingOptions* mapping) {
  cmd->add_flag("--geometric", mapping->geometric_only,
                "Register by geometry only (ICP), even when there is colour");
  cmd->add_option("--loop-max-rotation", mapping->loop_max_rotation_deg,
                  "Refine: no loop closure between views turned further apart, degrees")
      ->capture_default_str();
  cmd->add_option("--wide-loops", mapping->wide_loops_per_keyframe,
                  "Refine: also register up to this many wider loop closures per keyframe, each "
                  "kept only where the graph without them agrees to 1 cm")
      ->capture_default_str();
  cmd->add_option("--odometry-jump", mapping->odometry_jump_m,
                  "Refine: a step of the odometry this far off its neighbours is a "
                  "relocalisation jump, metres (0 = off)")
      ->capture_default_str();
  cmd->add_option("--keyframe-distance", mapping->keyframe_translation_m,
                  "New keyframe after this many metres")
      ->capture_default_str();
}

}  // namespace

void AddIntegrateCommand(CLI::App& app) {
  struct Args {
    std::vector<std::string> paths;
    IntegrateOptions options;
    std::string poses = "auto";
    bool skip_mapping = false;
    bool no_loops = false;
  };
  auto args = std::make_shared<Args>();
  IntegrateOptions& o = args->options;
  CLI::App* cmd = app.add_subcommand(
      "integrate",
      "Estimate camera poses and fuse a mesh: scene/trajectory.log, integrated.ply, cloud.ply, "
      "integrate_report.json");
  cmd->add_option("scenes", args->paths, "Scene folders, or dataset folders of scenes")->required();
  cmd->add_option("--poses", args->poses,
                  "auto (refine odometry, track scenes without poses, keep ground truth) | keep | "
                  "refine | slam")
      ->capture_default_str();
  cmd->add_flag("--skip-mapping", args->skip_mapping, "Use the poses of frames.csv as they are");
  cmd->add_flag("--no-loop-closure", args->no_loops, "Register consecutive keyframes only");
  AddMappingOptions(cmd, &o.mapping);
  CLI::Option* voxel = cmd->add_option(
      "--voxel-size", o.tsdf.voxel_size,
      "TSDF voxel size, metres (default: 0.5 % of the median depth, clamped to 0.003..0.01)");
  AddFusionOptions(cmd, &o.tsdf);
  cmd->add_option("--confidence", o.frames.confidence_threshold,
                  "Zero depth where confidence is below this (0, 1, 2), when the scene has "
                  "confidence maps")
      ->capture_default_str();
  AddEdgeFilterOption(cmd, &o.frames.edge_filter);
  cmd->add_option("--min-weight", o.min_weight, "Mesh voxels observed at least this many times")
      ->capture_default_str();
  cmd->add_option("--min-component", o.min_component_triangles,
                  "Remove disconnected mesh pieces with fewer triangles (0 keeps all)")
      ->capture_default_str();
  cmd->add_option("--fuse-every", o.fuse_every, "Fuse every N-th frame (poses are kept for all)")
      ->capture_default_str();
  cmd->add_flag("!--no-cloud", o.write_cloud, "Do not write scene/cloud.ply");
  cmd->callback([args, voxel]() {
    IntegrateOptions options = args->options;
    options.voxel_size_from_depth = voxel->count() == 0;
    try {
      options.mapping.mode = args->skip_mapping ? PoseMode::kKeep : ParsePoseMode(args->poses);
    } catch (const OptionError& e) {
      throw AsFlagError(e, {{"mode", "--poses"}});
    }
    options.mapping.loop_closure = !args->no_loops;
    ValidateOptions(options, {{"tsdf.voxel_size", "--voxel-size"},
                              {"tsdf.truncation_voxels", "--truncation"},
                              {"tsdf.behind_voxels", "--behind"},
                              {"tsdf.max_depth", "--max-depth"},
                              {"tsdf.min_depth", "--min-depth"},
                              {"frames.confidence_threshold", "--confidence"},
                              {"mapping.keyframe_translation_m", "--keyframe-distance"},
                              {"mapping.loop_max_rotation_deg", "--loop-max-rotation"},
                              {"mapping.odometry_jump_m", "--odometry-jump"},
                              {"mapping.wide_loops_per_keyframe", "--wide-loops"},
                              {"min_weight", "--min-weight"},
                              {"fuse_every", "--fuse-every"}});
    for (const std::string& path : args->paths) {
      for (const fs::path& scene : ScenesIn(path)) {
        const IntegrateResult r = IntegrateScene(scene, options);
        char line[512];
        std::snprintf(line, sizeof(line),
                      "integrated %s: %d/%d frames fused, poses %s (%d keyframes, %d loop "
                      "closures), %.1f mm voxels, mesh %zu vertices %zu triangles in %.1f s",
                      scene.string().c_str(), r.fused, r.frames, r.mode.c_str(), r.keyframes,
                      r.loops_accepted, r.voxel_size * 1000, r.vertices, r.triangles, r.seconds);
        LogInfo(line);
      }
    }
  });
}

}  // namespace scenelabel::cli

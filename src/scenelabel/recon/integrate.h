// `scenelabel integrate`: poses (mapping.h), TSDF fusion (tsdf_volume.h) and marching cubes for an
// imported scene. Writes scene/trajectory.log, integrated.ply, cloud.ply and integrate_report.json,
// all staged and renamed into place together.
#pragma once

#include <filesystem>
#include <string>

#include "scenelabel/recon/mapping.h"
#include "scenelabel/recon/scene_frames.h"
#include "scenelabel/recon/tsdf_volume.h"

namespace scenelabel {

struct IntegrateOptions {
  MappingOptions mapping;
  TsdfOptions tsdf;
  FrameLoadOptions frames;
  float min_weight = 2.0f;  // voxels observed fewer times are not meshed (at most the frames)
  int fuse_every = 1;       // fuse every n-th frame (poses are still estimated for all)
  size_t min_component_triangles = 100;  // smaller disconnected mesh pieces are removed
  bool write_cloud = true;
  // Pick tsdf.voxel_size from the depth (VoxelSizeForDepth of the scene's median depth) instead of
  // taking it as given. The command line sets it when --voxel-size is not given.
  bool voxel_size_from_depth = false;

  void Validate() const;  // throws OptionError naming the field
};

struct IntegrateResult {
  int frames = 0;
  int fused = 0;
  int dropped = 0;
  int keyframes = 0;
  int loops_accepted = 0;
  int loops_rejected = 0;
  size_t vertices = 0;
  size_t triangles = 0;
  double seconds = 0.0;
  double voxel_size = 0.0;  // metres, as given or as picked from the depth
  std::string mode;
};

// The voxel size for a scene whose valid depth has this median, seen by a depth camera of this
// focal length (pixels): 0.5 % of the depth or the width of two depth pixels there, whichever is
// finer, clamped to 3 mm..1 cm. A phone scan of a room at 2 m and more keeps 1 cm; a 640x480 sensor
// over a desk at 1.1 m gets 4.3 mm.
double VoxelSizeForDepth(double median_depth_m, double depth_focal_px);
// The median of the valid depth (after the frames' depth range and filters) over up to
// `max_frames` frames spread evenly through the scene; 0 when no frame has valid depth.
double MedianSceneDepth(const SceneFrames& frames, int max_frames = 24);

IntegrateResult IntegrateScene(const std::filesystem::path& scene, const IntegrateOptions& options);

}  // namespace scenelabel

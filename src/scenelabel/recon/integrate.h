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
  float min_weight = 2.0f;  // voxels observed fewer times are not meshed
  int fuse_every = 1;       // fuse every n-th frame (poses are still estimated for all)
  size_t min_component_triangles = 100;  // smaller disconnected mesh pieces are removed
  bool write_cloud = true;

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
  std::string mode;
};

IntegrateResult IntegrateScene(const std::filesystem::path& scene, const IntegrateOptions& options);

}  // namespace scenelabel

// Rendering of synthetic frames: shaded colour and instance ids at colour resolution, and
// phone-LiDAR-like depth and confidence at depth resolution.
#pragma once

#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

#include "scenelabel/geometry/pinhole_camera.h"
#include "scenelabel/geometry/rigid3d.h"
#include "scenelabel/render/ray_caster.h"
#include "scenelabel/synth/synth_scene.h"

namespace scenelabel {

class SynthRenderer {
 public:
  // `world` must outlive the renderer; poses passed to the methods are in the world's frame.
  explicit SynthRenderer(const SynthWorld& world);

  // 8-bit BGR image and uint16 instance ids (0 = background, k = k-th object).
  void RenderColor(const PinholeCamera& camera, const Rigid3d& world_from_camera, cv::Mat* bgr,
                   cv::Mat* instance) const;

  // uint16 depth in mm and uint8 confidence 0/1/2. Depth is rendered at twice the resolution
  // and averaged 2x2, so that pixels straddling an edge mix both depths (flying pixels, as phone
  // LiDAR shows), then noise grows with distance; `noise` = 0 gives the exact mean depth.
  void RenderDepth(const PinholeCamera& camera, const Rigid3d& world_from_camera, double noise,
                   uint64_t seed, cv::Mat* depth_mm, cv::Mat* confidence) const;

 private:
  const SynthWorld& world_;
  RayCaster caster_;
};

}  // namespace scenelabel

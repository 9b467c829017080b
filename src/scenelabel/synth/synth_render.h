// Rendering of synthetic frames: shaded colour and instance ids at colour resolution, and
// phone-LiDAR-like depth and confidence at depth resolution.
#pragma once

#include <cstdint>
#include <memory>
#include <opencv2/core.hpp>
#include <vector>

#include "scenelabel/geometry/pinhole_camera.h"
#include "scenelabel/geometry/rigid3d.h"
#include "scenelabel/render/rasterizer.h"
#include "scenelabel/render/ray_caster.h"
#include "scenelabel/synth/synth_scene.h"

namespace scenelabel {

class SynthRenderer {
 public:
  // `world` must outlive the renderer; poses passed to the methods are in the world's frame.
  explicit SynthRenderer(const SynthWorld& world);

  // 8-bit BGR image and uint16 instance ids (0 = background, k = k-th object). Rasterized; with
  // shading_step n > 1 the colour is shaded at 1/n of the size and scaled up (a camera's softer
  // detail, and n^2 times less shading), the instance ids stay exact at full size. shading_step 0
  // ray-casts every pixel instead (the simple preset's captures, kept as they were).
  void RenderColor(const PinholeCamera& camera, const Rigid3d& world_from_camera, cv::Mat* bgr,
                   cv::Mat* instance, int shading_step = 1) const;

  // uint16 depth in mm and uint8 confidence 0/1/2. Depth is rendered at twice the resolution
  // and averaged 2x2, so that pixels straddling an edge mix both depths (flying pixels, as phone
  // LiDAR shows), then noise grows with distance; `noise` = 0 gives the exact mean depth.
  void RenderDepth(const PinholeCamera& camera, const Rigid3d& world_from_camera, double noise,
                   uint64_t seed, cv::Mat* depth_mm, cv::Mat* confidence) const;

 private:
  void RayCastColor(const PinholeCamera& camera, const Rigid3d& world_from_camera, cv::Mat* bgr,
                    cv::Mat* instance) const;
  RasterImage Rasterize(const PinholeCamera& camera, const Rigid3d& world_from_camera) const;
  void Shade(const PinholeCamera& camera, const Rigid3d& world_from_camera,
             const RasterImage& image, cv::Mat* bgr) const;

  const SynthWorld& world_;
  RayCaster caster_;  // depth: exact rays at twice the depth resolution
  // Colour: all surfaces in one rasterizer (about 20x faster than rays at 1920x1440), with each
  // triangle's surface and its index there.
  std::unique_ptr<Rasterizer> rasterizer_;
  std::vector<int> triangle_surface_, triangle_local_;
};

}  // namespace scenelabel

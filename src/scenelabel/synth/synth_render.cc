#include "scenelabel/synth/synth_render.h"

#include <tbb/parallel_for.h>

#include <cmath>
#include <random>

namespace scenelabel {

SynthRenderer::SynthRenderer(const SynthWorld& world) : world_(world) {
  for (const SynthSurface& s : world_.surfaces) caster_.AddMesh(s.mesh);
  caster_.Commit();
}

void SynthRenderer::RenderColor(const PinholeCamera& camera, const Rigid3d& world_from_camera,
                                cv::Mat* bgr, cv::Mat* instance) const {
  HitImage hits;
  caster_.Render(camera, world_from_camera, &hits);
  bgr->create(camera.height, camera.width, CV_8UC3);
  instance->create(camera.height, camera.width, CV_16UC1);
  const Eigen::Vector3f eye = world_from_camera.translation.cast<float>();
  tbb::parallel_for(0, camera.height, [&](int row) {
    cv::Vec3b* out = bgr->ptr<cv::Vec3b>(row);
    uint16_t* ids = instance->ptr<uint16_t>(row);
    for (int col = 0; col < camera.width; ++col) {
      const size_t i = hits.Index(row, col);
      if (hits.mesh[i] < 0) {
        out[col] = cv::Vec3b(0, 0, 0);
        ids[col] = 0;
        continue;
      }
      const SynthSurface& surface = world_.surfaces[hits.mesh[i]];
      const Eigen::Vector3i& tri = surface.mesh.triangles[hits.triangle[i]];
      const float u = hits.u[i], v = hits.v[i];
      const Eigen::Vector3f point = (1 - u - v) * surface.mesh.vertices[tri[0]] +
                                    u * surface.mesh.vertices[tri[1]] +
                                    v * surface.mesh.vertices[tri[2]];
      Eigen::Vector3f normal = ((1 - u - v) * surface.mesh.normals[tri[0]] +
                                u * surface.mesh.normals[tri[1]] + v * surface.mesh.normals[tri[2]])
                                   .normalized();
      if (normal.dot(eye - point) < 0) normal = -normal;
      const Eigen::Vector3f rgb = ShadeSurface(surface.material, point, normal);
      out[col] = cv::Vec3b(static_cast<uint8_t>(rgb.z()), static_cast<uint8_t>(rgb.y()),
                           static_cast<uint8_t>(rgb.x()));
      ids[col] = static_cast<uint16_t>(surface.instance);
    }
  });
}

void SynthRenderer::RenderDepth(const PinholeCamera& camera, const Rigid3d& world_from_camera,
                                double noise, uint64_t seed, cv::Mat* depth_mm,
                                cv::Mat* confidence) const {
  const PinholeCamera fine = camera.Scaled(2 * camera.width, 2 * camera.height);
  HitImage hits;
  caster_.Render(fine, world_from_camera, &hits);
  depth_mm->create(camera.height, camera.width, CV_16UC1);
  confidence->create(camera.height, camera.width, CV_8UC1);
  constexpr double kMaxRangeM = 5.0;
  tbb::parallel_for(0, camera.height, [&](int row) {
    std::mt19937_64 rng(seed * 2654435761ULL + static_cast<uint64_t>(row));
    std::normal_distribution<double> gauss(0.0, 1.0);
    std::uniform_real_distribution<double> uniform(0.0, 1.0);
    uint16_t* d = depth_mm->ptr<uint16_t>(row);
    uint8_t* c = confidence->ptr<uint8_t>(row);
    for (int col = 0; col < camera.width; ++col) {
      double sum = 0, lo = 1e9, hi = 0;
      int valid = 0;
      for (int k = 0; k < 4; ++k) {
        const float z = hits.depth[hits.Index(2 * row + k / 2, 2 * col + k % 2)];
        if (z <= 0) continue;
        ++valid;
        sum += z;
        lo = std::min<double>(lo, z);
        hi = std::max<double>(hi, z);
      }
      double z = valid > 0 ? sum / valid : 0.0;
      uint8_t conf = 2;
      if (valid < 4 || z > kMaxRangeM) {
        z = 0;
        conf = 0;
      } else {
        // The four samples of a pixel spread apart on slanted surfaces (more with distance) and
        // much more across an occluding edge: that is where the sensor is unsure.
        const double spread = hi - lo;
        const double slanted = 0.02 + 0.015 * z * z;
        if (noise > 0 && spread > 2 * slanted)
          conf = 0;
        else if (spread > slanted || z > 3.5)
          conf = 1;
        z += noise * (0.0015 + 0.0025 * z) * gauss(rng);
        // Rare dropouts, as on dark or shiny surfaces.
        if (noise > 0 && uniform(rng) < 0.003 * noise) {
          z = 0;
          conf = 0;
        }
      }
      d[col] = static_cast<uint16_t>(std::lround(std::clamp(z * 1000.0, 0.0, 65535.0)));
      c[col] = conf;
    }
  });
}

}  // namespace scenelabel

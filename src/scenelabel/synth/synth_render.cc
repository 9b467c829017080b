#include "scenelabel/synth/synth_render.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <random>

namespace scenelabel {

SynthRenderer::SynthRenderer(const SynthWorld& world) : world_(world) {
  Mesh all;
  for (size_t k = 0; k < world_.surfaces.size(); ++k) {
    const Mesh& mesh = world_.surfaces[k].mesh;
    caster_.AddMesh(mesh);
    for (size_t t = 0; t < mesh.triangles.size(); ++t) {
      triangle_surface_.push_back(static_cast<int>(k));
      triangle_local_.push_back(static_cast<int>(t));
    }
    Mesh copy;
    copy.vertices = mesh.vertices;
    copy.triangles = mesh.triangles;
    all.Append(copy);
  }
  caster_.Commit();
  rasterizer_ = std::make_unique<Rasterizer>(all);
}

namespace {

// The surface point, barycentric weights and interpolated normal where the ray of `pixel`
// meets triangle `tri` of `mesh` at depth z.
Eigen::Vector3f SurfaceNormal(const Mesh& mesh, const Eigen::Vector3i& tri,
                              const Eigen::Vector3f& point) {
  const Eigen::Vector3f& a = mesh.vertices[tri[0]];
  const Eigen::Vector3f e1 = mesh.vertices[tri[1]] - a, e2 = mesh.vertices[tri[2]] - a;
  const Eigen::Vector3f d = point - a;
  const float d11 = e1.dot(e1), d12 = e1.dot(e2), d22 = e2.dot(e2);
  const float p1 = d.dot(e1), p2 = d.dot(e2);
  const float det = d11 * d22 - d12 * d12;
  float u = 0, v = 0;
  if (std::abs(det) > 1e-20f) {
    u = std::clamp((d22 * p1 - d12 * p2) / det, 0.0f, 1.0f);
    v = std::clamp((d11 * p2 - d12 * p1) / det, 0.0f, 1.0f - u);
  }
  return ((1 - u - v) * mesh.normals[tri[0]] + u * mesh.normals[tri[1]] + v * mesh.normals[tri[2]])
      .normalized();
}

}  // namespace

RasterImage SynthRenderer::Rasterize(const PinholeCamera& camera,
                                     const Rigid3d& world_from_camera) const {
  RasterImage image;
  image.Reset(camera.width, camera.height);
  constexpr int kBands = 16;
  tbb::parallel_for(0, kBands, [&](int band) {
    const PixelWindow window{0, camera.height * band / kBands, camera.width,
                             camera.height * (band + 1) / kBands};
    rasterizer_->Render(camera, world_from_camera, &image, &window);
  });
  return image;
}

void SynthRenderer::Shade(const PinholeCamera& camera, const Rigid3d& world_from_camera,
                          const RasterImage& image, cv::Mat* bgr) const {
  bgr->create(camera.height, camera.width, CV_8UC3);
  const Eigen::Vector3f eye = world_from_camera.translation.cast<float>();
  const Eigen::Matrix3f rotation = world_from_camera.rotation.toRotationMatrix().cast<float>();
  tbb::parallel_for(0, camera.height, [&](int row) {
    cv::Vec3b* out = bgr->ptr<cv::Vec3b>(row);
    for (int col = 0; col < camera.width; ++col) {
      const size_t i = image.Index(row, col);
      const int t = image.triangle[i];
      if (t < 0) {
        out[col] = cv::Vec3b(0, 0, 0);
        continue;
      }
      const SynthSurface& surface = world_.surfaces[triangle_surface_[t]];
      const Eigen::Vector3i& tri = surface.mesh.triangles[triangle_local_[t]];
      const Eigen::Vector3f in_camera =
          camera.Unproject(Eigen::Vector2d(col, row), image.Depth(i)).cast<float>();
      const Eigen::Vector3f point = rotation * in_camera + eye;
      Eigen::Vector3f normal = SurfaceNormal(surface.mesh, tri, point);
      if (normal.dot(eye - point) < 0) normal = -normal;
      const Eigen::Vector3f rgb = ShadeSurface(surface.material, point, normal);
      out[col] = cv::Vec3b(static_cast<uint8_t>(rgb.z()), static_cast<uint8_t>(rgb.y()),
                           static_cast<uint8_t>(rgb.x()));
    }
  });
}

void SynthRenderer::RayCastColor(const PinholeCamera& camera, const Rigid3d& world_from_camera,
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

void SynthRenderer::RenderColor(const PinholeCamera& camera, const Rigid3d& world_from_camera,
                                cv::Mat* bgr, cv::Mat* instance, int shading_step) const {
  if (shading_step <= 0) {
    RayCastColor(camera, world_from_camera, bgr, instance);
    return;
  }
  const RasterImage image = Rasterize(camera, world_from_camera);
  instance->create(camera.height, camera.width, CV_16UC1);
  tbb::parallel_for(0, camera.height, [&](int row) {
    uint16_t* ids = instance->ptr<uint16_t>(row);
    for (int col = 0; col < camera.width; ++col) {
      const int t = image.triangle[image.Index(row, col)];
      ids[col] = t < 0 ? 0 : static_cast<uint16_t>(world_.surfaces[triangle_surface_[t]].instance);
    }
  });
  if (shading_step <= 1) {
    Shade(camera, world_from_camera, image, bgr);
    return;
  }
  const PinholeCamera coarse =
      camera.Scaled(camera.width / shading_step, camera.height / shading_step);
  cv::Mat small;
  Shade(coarse, world_from_camera, Rasterize(coarse, world_from_camera), &small);
  cv::resize(small, *bgr, cv::Size(camera.width, camera.height), 0, 0, cv::INTER_LINEAR);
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

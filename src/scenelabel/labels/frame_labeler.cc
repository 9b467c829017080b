#include "scenelabel/labels/frame_labeler.h"

#include <tbb/combinable.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <numeric>

#include "scenelabel/render/ray_caster.h"
#include "scenelabel/util/error.h"

namespace scenelabel {

namespace {

// The part of `scene` with at least one vertex inside `box`.
Mesh InBoxPart(const Mesh& scene, const OrientedBox& box) {
  std::vector<char> inside(scene.vertices.size());
  for (size_t v = 0; v < scene.vertices.size(); ++v)
    inside[v] = box.Contains(scene.vertices[v].cast<double>());
  std::vector<char> keep(scene.triangles.size());
  for (size_t t = 0; t < scene.triangles.size(); ++t) {
    const auto& tri = scene.triangles[t];
    keep[t] = inside[tri.x()] || inside[tri.y()] || inside[tri.z()];
  }
  return scene.SelectTriangles(keep);
}

struct Bounds {
  int x_min = std::numeric_limits<int>::max(), y_min = std::numeric_limits<int>::max();
  int x_max = -1, y_max = -1;
  long long count = 0;
  void Add(int x, int y) {
    x_min = std::min(x_min, x);
    y_min = std::min(y_min, y);
    x_max = std::max(x_max, x);
    y_max = std::max(y_max, y);
    ++count;
  }
  void Merge(const Bounds& o) {
    x_min = std::min(x_min, o.x_min);
    y_min = std::min(y_min, o.y_min);
    x_max = std::max(x_max, o.x_max);
    y_max = std::max(y_max, o.y_max);
    count += o.count;
  }
  PixelBox Box() const {
    if (count == 0) return {};
    return {x_min, y_min, x_max + 1, y_max + 1};
  }
};

}  // namespace

struct FrameLabeler::Impl {
  RayCaster scene;
  std::vector<BoxAnnotation> boxes;
  std::vector<int> by_volume;  // box indices, smallest first
  std::vector<std::unique_ptr<RayCaster>> parts;
  std::vector<Mesh> part_meshes;
  std::vector<KeypointAnnotation> keypoints;
};

FrameLabeler::FrameLabeler(const Mesh& scene, const Annotations& annotations)
    : impl_(std::make_unique<Impl>()) {
  SL_CHECK(!scene.triangles.empty());
  impl_->scene.AddMesh(scene);
  impl_->scene.Commit();
  impl_->boxes = annotations.boxes;
  impl_->keypoints = annotations.keypoints;
  impl_->by_volume.resize(impl_->boxes.size());
  std::iota(impl_->by_volume.begin(), impl_->by_volume.end(), 0);
  std::stable_sort(impl_->by_volume.begin(), impl_->by_volume.end(), [&](int a, int b) {
    return impl_->boxes[a].box.Volume() < impl_->boxes[b].box.Volume();
  });
  for (const BoxAnnotation& b : impl_->boxes) {
    impl_->part_meshes.push_back(InBoxPart(scene, b.box));
    auto caster = std::make_unique<RayCaster>();
    if (!impl_->part_meshes.back().triangles.empty()) {
      caster->AddMesh(impl_->part_meshes.back());
      caster->Commit();
    }
    impl_->parts.push_back(std::move(caster));
  }
}

FrameLabeler::~FrameLabeler() = default;

FrameLabels FrameLabeler::Label(const PinholeCamera& camera,
                                const Rigid3d& world_from_camera) const {
  const Impl& m = *impl_;
  const int w = camera.width, h = camera.height;
  const int num_boxes = static_cast<int>(m.boxes.size());
  FrameLabels out;
  out.instance = cv::Mat::zeros(h, w, CV_16UC1);
  const Rigid3d camera_from_world = world_from_camera.Inverse();
  const Eigen::Matrix3d R = world_from_camera.rotation.toRotationMatrix();
  const Eigen::Vector3d origin = world_from_camera.translation;
  auto ray = [&](double u, double v) {  // world direction with z = 1 in the camera
    return Eigen::Vector3d(R * Eigen::Vector3d((u - camera.cx) / camera.fx, (v - camera.cy) / camera.fy, 1.0));
  };

  // 1. The nearest scene surface per pixel, and the box that owns it.
  HitImage hits;
  m.scene.Render(camera, world_from_camera, &hits);
  tbb::combinable<std::vector<Bounds>> visible([&] { return std::vector<Bounds>(num_boxes); });
  tbb::parallel_for(0, h, [&](int row) {
    uint16_t* dst = out.instance.ptr<uint16_t>(row);
    auto& bounds = visible.local();
    for (int col = 0; col < w; ++col) {
      const float t = hits.depth[hits.Index(row, col)];
      if (!(t > 0)) continue;
      const Eigen::Vector3d p = origin + ray(col, row) * t;
      for (int k : m.by_volume) {
        if (m.boxes[k].box.Contains(p)) {
          dst[col] = static_cast<uint16_t>(k + 1);
          bounds[k].Add(col, row);
          break;
        }
      }
    }
  });
  std::vector<Bounds> vis(num_boxes);
  visible.combine_each([&](const std::vector<Bounds>& b) {
    for (int k = 0; k < num_boxes; ++k) vis[k].Merge(b[k]);
  });

  // 2. Per visible box: its own geometry alone (amodal), truncation, the 3D box.
  for (int k = 0; k < num_boxes; ++k) {
    if (vis[k].count == 0) continue;
    const BoxAnnotation& a = m.boxes[k];
    BoxLabel label;
    label.instance = k;
    label.class_id = a.class_id;
    label.visible_pixels = vis[k].count;
    label.visible_box = vis[k].Box();
    label.camera_from_box = camera_from_world * a.box.WorldFromBox();
    label.dimensions = a.box.dimensions;
    const auto corners = a.box.Corners();
    // Pixel window of the box's projection (the whole image when a corner is behind the camera).
    double u0 = 0, v0 = 0, u1 = w - 1, v1 = h - 1;
    bool all_in_front = true;
    double cu0 = 1e18, cv0 = 1e18, cu1 = -1e18, cv1 = -1e18;
    for (int c = 0; c < 8; ++c) {
      const Eigen::Vector3d q = camera_from_world * corners[c];
      label.corner_depths[c] = q.z();
      if (q.z() <= 1e-6) {
        all_in_front = false;
        label.corners[c] = Eigen::Vector2d(std::nan(""), std::nan(""));
        continue;
      }
      label.corners[c] = camera.Project(q);
      cu0 = std::min(cu0, label.corners[c].x());
      cv0 = std::min(cv0, label.corners[c].y());
      cu1 = std::max(cu1, label.corners[c].x());
      cv1 = std::max(cv1, label.corners[c].y());
    }
    if (all_in_front) {
      u0 = std::max(0.0, std::floor(cu0));
      v0 = std::max(0.0, std::floor(cv0));
      u1 = std::min(w - 1.0, std::ceil(cu1));
      v1 = std::min(h - 1.0, std::ceil(cv1));
    }
    // Truncation: in-box vertices that project outside the image or lie behind the camera.
    for (const auto& vtx : m.part_meshes[k].vertices) {
      if (!a.box.Contains(vtx.cast<double>())) continue;
      const Eigen::Vector3d q = camera_from_world * vtx.cast<double>();
      if (q.z() <= 1e-6) {
        label.truncated = true;
        break;
      }
      const Eigen::Vector2d uv = camera.Project(q);
      if (uv.x() < -0.5 || uv.y() < -0.5 || uv.x() >= w - 0.5 || uv.y() >= h - 0.5) {
        label.truncated = true;
        break;
      }
    }
    const RayCaster& part = *m.parts[k];
    const int r0 = static_cast<int>(v0), r1 = static_cast<int>(v1);
    const int c0 = static_cast<int>(u0), c1 = static_cast<int>(u1);
    tbb::combinable<Bounds> amodal;
    if (!m.part_meshes[k].triangles.empty() && r1 >= r0 && c1 >= c0) {
      tbb::parallel_for(r0, r1 + 1, [&](int row) {
        Bounds& b = amodal.local();
        for (int col = c0; col <= c1; ++col) {
          const Eigen::Vector3d d = ray(col, row);
          const RayHit hit = part.Intersect(origin.cast<float>(), d.cast<float>());
          if (!hit.Valid()) continue;
          if (a.box.Contains(origin + d * hit.t)) b.Add(col, row);
        }
      });
    }
    Bounds am;
    amodal.combine_each([&](const Bounds& b) { am.Merge(b); });
    label.amodal_pixels = std::max(am.count, label.visible_pixels);
    label.amodal_box = am.count > 0 ? am.Box() : label.visible_box;
    label.visible_fraction = double(label.visible_pixels) / double(label.amodal_pixels);
    out.boxes.push_back(label);
  }

  // 3. Keypoints, hidden when the scene is in front of them.
  for (int i = 0; i < static_cast<int>(m.keypoints.size()); ++i) {
    const KeypointAnnotation& kp = m.keypoints[i];
    KeypointLabel label;
    label.index = i;
    label.class_id = kp.class_id;
    const Eigen::Vector3d q = camera_from_world * kp.position;
    label.depth = q.z();
    if (q.z() > 1e-6) {
      label.pixel = camera.Project(q);
      label.in_image = label.pixel.x() >= -0.5 && label.pixel.y() >= -0.5 &&
                       label.pixel.x() < w - 0.5 && label.pixel.y() < h - 0.5;
      if (label.in_image) {
        const Eigen::Vector3d d = kp.position - origin;
        const double dist = d.norm();
        const float t_far = static_cast<float>(std::max(0.0, 1.0 - keypoint_tolerance_m / dist));
        const RayHit hit = m.scene.Intersect(origin.cast<float>(), d.cast<float>(), 0.0f, t_far);
        label.visible = !hit.Valid();
      }
    }
    out.keypoints.push_back(label);
  }
  return out;
}

}  // namespace scenelabel

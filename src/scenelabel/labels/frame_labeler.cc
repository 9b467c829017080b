#include "scenelabel/labels/frame_labeler.h"

#include <tbb/enumerable_thread_specific.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <numeric>

#include "scenelabel/render/rasterizer.h"
#include "scenelabel/util/error.h"

namespace scenelabel {

namespace {

struct Bounds {
  int x_min = std::numeric_limits<int>::max(), y_min = std::numeric_limits<int>::max();
  int x_max = -1, y_max = -1;
  long long count = 0;
  void Add(int x, int y) { AddSpan(x, x + 1, y); }
  // Pixels [x0, x1) of row y.
  void AddSpan(int x0, int x1, int y) {
    x_min = std::min(x_min, x0);
    y_min = std::min(y_min, y);
    x_max = std::max(x_max, x1 - 1);
    y_max = std::max(y_max, y);
    count += x1 - x0;
  }
  PixelBox Box() const {
    if (count == 0) return {};
    return {x_min, y_min, x_max + 1, y_max + 1};
  }
};

// Point-in-box test in the box frame, precomputed.
struct BoxTest {
  Eigen::Matrix3d box_from_world;
  Eigen::Vector3d center, half;
  explicit BoxTest(const OrientedBox& b)
      : box_from_world(b.rotation.toRotationMatrix().transpose()),
        center(b.center),
        half(b.dimensions / 2) {}
  bool Contains(const Eigen::Vector3d& p) const {
    const Eigen::Vector3d q = box_from_world * (p - center);
    return std::abs(q.x()) <= half.x() && std::abs(q.y()) <= half.y() &&
           std::abs(q.z()) <= half.z();
  }
};

// Pixel bounds [col0, col1) x [row0, row1) of the box's projection: where its surface points can
// appear. The whole image when a corner is behind the camera; empty when it is outside.
PixelWindow ProjectedWindow(const OrientedBox& box, const PinholeCamera& camera,
                            const Rigid3d& camera_from_world) {
  const int w = camera.width, h = camera.height;
  double u0 = 1e18, v0 = 1e18, u1 = -1e18, v1 = -1e18;
  for (const Eigen::Vector3d& corner : box.Corners()) {
    const Eigen::Vector3d q = camera_from_world * corner;
    if (q.z() <= 1e-6) return {0, 0, w, h};
    const Eigen::Vector2d uv = camera.Project(q);
    u0 = std::min(u0, uv.x());
    v0 = std::min(v0, uv.y());
    u1 = std::max(u1, uv.x());
    v1 = std::max(v1, uv.y());
  }
  PixelWindow win;
  win.col0 = static_cast<int>(std::clamp(std::floor(u0), 0.0, double(w)));
  win.row0 = static_cast<int>(std::clamp(std::floor(v0), 0.0, double(h)));
  win.col1 = static_cast<int>(std::clamp(std::ceil(u1) + 1, 0.0, double(w)));
  win.row1 = static_cast<int>(std::clamp(std::ceil(v1) + 1, 0.0, double(h)));
  return win;
}

// `box` grown along its own axes until it holds `points`.
OrientedBox EnclosingBox(const OrientedBox& box, const std::vector<Eigen::Vector3d>& points) {
  const Eigen::Matrix3d box_from_world = box.rotation.toRotationMatrix().transpose();
  Eigen::Vector3d lo = -box.dimensions / 2, hi = box.dimensions / 2;
  for (const Eigen::Vector3d& p : points) {
    const Eigen::Vector3d q = box_from_world * (p - box.center);
    lo = lo.cwiseMin(q);
    hi = hi.cwiseMax(q);
  }
  OrientedBox out = box;
  out.center = box.center + box.rotation * ((lo + hi) / 2);
  out.dimensions = hi - lo;
  return out;
}

// Replaces overlapping windows by their common bounds until no two overlap.
void MergeWindows(std::vector<PixelWindow>* windows) {
  auto overlap = [](const PixelWindow& a, const PixelWindow& b) {
    return a.col0 < b.col1 && b.col0 < a.col1 && a.row0 < b.row1 && b.row0 < a.row1;
  };
  for (bool merged = true; merged;) {
    merged = false;
    for (size_t i = 0; i < windows->size() && !merged; ++i) {
      for (size_t j = i + 1; j < windows->size() && !merged; ++j) {
        PixelWindow& a = (*windows)[i];
        const PixelWindow& b = (*windows)[j];
        if (!overlap(a, b)) continue;
        a = {std::min(a.col0, b.col0), std::min(a.row0, b.row0), std::max(a.col1, b.col1),
             std::max(a.row1, b.row1)};
        windows->erase(windows->begin() + static_cast<long>(j));
        merged = true;
      }
    }
  }
}

}  // namespace

namespace {

// Box indices from the smallest volume up (the smallest box wins where boxes overlap).
std::vector<int> BoxesBySize(const Annotations& annotations) {
  std::vector<int> by_volume(annotations.boxes.size());
  std::iota(by_volume.begin(), by_volume.end(), 0);
  std::stable_sort(by_volume.begin(), by_volume.end(), [&](int a, int b) {
    return annotations.boxes[a].box.Volume() < annotations.boxes[b].box.Volume();
  });
  return by_volume;
}

}  // namespace

LabelMesh PaperLabelMesh(const Mesh& scene, const Annotations& annotations) {
  const std::vector<int> by_volume = BoxesBySize(annotations);
  LabelMesh out;
  out.mesh = scene;
  out.owner.assign(scene.triangles.size(), -1);
  for (size_t t = 0; t < scene.triangles.size(); ++t) {
    const Eigen::Vector3i& tri = scene.triangles[t];
    for (const int k : by_volume) {
      int inside = 0;
      for (int v = 0; v < 3; ++v)
        inside += annotations.boxes[k].box.Contains(scene.vertices[tri[v]].cast<double>());
      if (inside >= 2) {
        out.owner[t] = k;
        break;
      }
    }
  }
  return out;
}

LabelMesh PlainLabelMesh(const Mesh& scene, const Annotations& annotations) {
  const std::vector<int> by_volume = BoxesBySize(annotations);
  std::vector<Eigen::AlignedBox3d> bounds;
  for (const BoxAnnotation& b : annotations.boxes) bounds.push_back(b.box.WorldBounds());
  LabelMesh out;
  out.mesh = scene;
  out.owner.assign(scene.triangles.size(), -1);
  for (size_t t = 0; t < scene.triangles.size(); ++t) {
    const Eigen::Vector3i& tri = scene.triangles[t];
    const Eigen::Vector3d a = scene.vertices[tri.x()].cast<double>();
    const Eigen::Vector3d b = scene.vertices[tri.y()].cast<double>();
    const Eigen::Vector3d c = scene.vertices[tri.z()].cast<double>();
    Eigen::AlignedBox3d tri_bounds(a);
    tri_bounds.extend(b);
    tri_bounds.extend(c);
    for (int k : by_volume) {
      if (!bounds[k].intersects(tri_bounds)) continue;
      if (annotations.boxes[k].box.MeetsTriangle(a, b, c)) {
        out.owner[t] = k;
        break;
      }
    }
  }
  return out;
}

namespace {
class DepthLookup;
}  // namespace

struct FrameLabeler::Impl {
  LabelMesh label_mesh;
  bool clip_to_box = true;
  std::unique_ptr<Rasterizer> scene;
  std::vector<BoxAnnotation> boxes;
  std::vector<BoxTest> tests;
  std::vector<std::unique_ptr<Rasterizer>> parts;             // the triangles each box owns
  std::vector<std::vector<Eigen::Vector3d>> in_box_vertices;  // their vertices inside the box
  std::vector<std::vector<Eigen::Vector3d>> part_vertices;    // all their vertices
  std::vector<OrientedBox> regions;  // each box grown to hold its triangles (no clipping)
  std::vector<KeypointAnnotation> keypoints;
  std::vector<RectangleAnnotation> rectangles;
  // Per-thread scratch buffers, reused from frame to frame (no page faults on fresh buffers).
  mutable tbb::enumerable_thread_specific<TileScratch> scene_tiles;
  mutable tbb::enumerable_thread_specific<RasterImage> part_image;

  // Whether one pass gives the amodal masks too: the scene's triangles carry their owner's bit
  // (at most 64 boxes), and with no clipping at the box faces an owned triangle's coverage is
  // its box's amodal mask, whatever lies in front. Otherwise each box's triangles are rendered
  // again on their own (AmodalBounds).
  static constexpr size_t kMaxOnePassBoxes = 64;  // bits of the coverage word
  bool AmodalInOnePass() const { return !clip_to_box && boxes.size() <= kMaxOnePassBoxes; }

  // The steps of Label, for one view.
  struct View;
  // What one pass over the scene gives besides the instance image.
  struct PassResult {
    std::vector<Bounds> visible, amodal;  // per box (amodal: when AmodalInOnePass)
    std::vector<float> keypoint_surface;  // per keypoint: z of the surface at its pixel, 0 = none
  };
  std::vector<PixelWindow> LabelWindows(const View& view, bool whole_image,
                                        std::vector<PixelWindow>* box_window,
                                        std::vector<Eigen::Vector3d>* keypoint_camera,
                                        std::vector<int>* keypoint_pixel) const;
  void RenderInstances(const View& view, const std::vector<PixelWindow>& windows,
                       const std::vector<int>& keypoint_pixel, const DepthCheck* depth_check,
                       FrameLabels* out, PassResult* pass) const;
  void LabelTile(const View& view, const RasterTile& tile, const DepthLookup* lookup,
                 const std::vector<int>& keypoint_pixel, FrameLabels* out, PassResult* pass) const;
  BoxLabel LabelBox(const View& view, int k, const Bounds& visible, const Bounds* amodal,
                    const PixelWindow& window) const;
  bool Truncated(const View& view, int k) const;
  Bounds AmodalBounds(const View& view, int k, const PixelWindow& window) const;
  std::vector<KeypointLabel> LabelKeypoints(const View& view,
                                            const std::vector<Eigen::Vector3d>& keypoint_camera,
                                            const std::vector<int>& keypoint_pixel,
                                            const std::vector<float>& surface_z,
                                            double tolerance_m) const;
  std::vector<RectangleLabel> LabelRectangles(const View& view) const;
};

// One frame's camera and pose.
struct FrameLabeler::Impl::View {
  const PinholeCamera& camera;
  Rigid3d world_from_camera, camera_from_world;
  Eigen::Matrix3d rotation;  // world_from_camera
  View(const PinholeCamera& c, const Rigid3d& pose)
      : camera(c),
        world_from_camera(pose),
        camera_from_world(pose.Inverse()),
        rotation(pose.rotation.toRotationMatrix()) {}
  // The surface point at pixel (col, row) of `cam` with camera depth z, in world coordinates.
  Eigen::Vector3d Point(const PinholeCamera& cam, int col, int row, double z) const {
    return world_from_camera.translation +
           rotation * Eigen::Vector3d((col - cam.cx) / cam.fx * z, (row - cam.cy) / cam.fy * z, z);
  }
};

namespace {

// The frame's own depth at a colour pixel: colour pixel -> nearest depth pixel, per column and
// row; whether it measured something nearer than z by more than the tolerance.
class DepthLookup {
 public:
  DepthLookup(const FrameLabeler::DepthCheck& check, const PinholeCamera& camera) : check_(check) {
    const PinholeCamera& d = check.camera;
    SL_CHECK(check.depth_m.type() == CV_32FC1 && check.depth_m.cols == d.width &&
             check.depth_m.rows == d.height);
    for (int col = 0; col < camera.width; ++col)
      cols_.push_back(static_cast<int>(std::lround((col - camera.cx) / camera.fx * d.fx + d.cx)));
    for (int row = 0; row < camera.height; ++row)
      rows_.push_back(static_cast<int>(std::lround((row - camera.cy) / camera.fy * d.fy + d.cy)));
  }
  bool MeasuredInFront(int col, int row, float z) const {
    const int dc = cols_[col], dr = rows_[row];
    if (dc < 0 || dr < 0 || dc >= check_.camera.width || dr >= check_.camera.height) return false;
    const float measured = check_.depth_m.at<float>(dr, dc);
    return measured > 0 && measured < z - check_.tolerance_m;
  }

 private:
  const FrameLabeler::DepthCheck& check_;
  std::vector<int> cols_, rows_;
};

}  // namespace

FrameLabeler::FrameLabeler(const Mesh& scene, const Annotations& annotations)
    : FrameLabeler(PlainLabelMesh(scene, annotations), annotations) {}

FrameLabeler::FrameLabeler(LabelMesh mesh, const Annotations& annotations)
    : impl_(std::make_unique<Impl>()) {
  SL_CHECK(!mesh.mesh.triangles.empty());
  SL_CHECK(mesh.owner.size() == mesh.mesh.triangles.size());
  Impl& m = *impl_;
  m.label_mesh = std::move(mesh);
  const Mesh& scene = m.label_mesh.mesh;
  m.scene = std::make_unique<Rasterizer>(scene);
  m.scene->SetTriangleValues(m.label_mesh.owner);  // the scene image holds owners
  if (annotations.boxes.size() <= Impl::kMaxOnePassBoxes) {
    std::vector<uint64_t> bits(scene.triangles.size(), 0);
    for (size_t t = 0; t < bits.size(); ++t)
      if (m.label_mesh.owner[t] >= 0) bits[t] = uint64_t{1} << m.label_mesh.owner[t];
    m.scene->SetTriangleCoverage(bits);
  }
  m.boxes = annotations.boxes;
  m.keypoints = annotations.keypoints;
  m.rectangles = annotations.rectangles;
  const int num_boxes = static_cast<int>(m.boxes.size());
  for (const BoxAnnotation& b : m.boxes) m.tests.emplace_back(b.box);
  std::vector<std::vector<char>> keep(num_boxes, std::vector<char>(scene.triangles.size(), 0));
  for (size_t t = 0; t < scene.triangles.size(); ++t) {
    const int k = m.label_mesh.owner[t];
    SL_CHECK(k >= -1 && k < num_boxes);
    if (k >= 0) keep[k][t] = 1;
  }
  for (int k = 0; k < num_boxes; ++k) {
    const Mesh part = scene.SelectTriangles(keep[k]);
    m.parts.push_back(part.triangles.empty() ? nullptr : std::make_unique<Rasterizer>(part));
    std::vector<Eigen::Vector3d> inside, all;
    for (const Eigen::Vector3f& v : part.vertices) {
      all.push_back(v.cast<double>());
      if (m.tests[k].Contains(v.cast<double>())) inside.push_back(v.cast<double>());
    }
    m.in_box_vertices.push_back(std::move(inside));
    m.regions.push_back(EnclosingBox(m.boxes[k].box, all));
    m.part_vertices.push_back(std::move(all));
  }
}

FrameLabeler::~FrameLabeler() = default;

void FrameLabeler::SetClipToBox(bool clip) { impl_->clip_to_box = clip; }

const LabelMesh& FrameLabeler::label_mesh() const { return impl_->label_mesh; }

// Where labels can be: a box's surface points project inside the bounds of its projected
// corners (the whole image when a corner is behind the camera), keypoints at their pixels
// (`keypoint_pixel`: row * width + col, -1 when none). Only those windows are rendered (merged
// until disjoint), which is exact and saves the rest.
std::vector<PixelWindow> FrameLabeler::Impl::LabelWindows(
    const View& view, bool whole_image, std::vector<PixelWindow>* box_window,
    std::vector<Eigen::Vector3d>* keypoint_camera, std::vector<int>* keypoint_pixel) const {
  const int w = view.camera.width, h = view.camera.height;
  std::vector<PixelWindow> windows;
  box_window->resize(boxes.size());
  for (size_t k = 0; k < boxes.size(); ++k) {
    const PixelWindow win = ProjectedWindow(clip_to_box ? boxes[k].box : regions[k], view.camera,
                                            view.camera_from_world);
    (*box_window)[k] = win;
    if (win.col1 > win.col0 && win.row1 > win.row0) windows.push_back(win);
  }
  keypoint_camera->resize(keypoints.size());
  keypoint_pixel->assign(keypoints.size(), -1);
  for (size_t i = 0; i < keypoints.size(); ++i) {
    const Eigen::Vector3d q = view.camera_from_world * keypoints[i].position;
    (*keypoint_camera)[i] = q;
    if (q.z() <= 1e-6) continue;
    const Eigen::Vector2d uv = view.camera.Project(q);
    if (!(uv.x() >= -0.5 && uv.y() >= -0.5 && uv.x() < w - 0.5 && uv.y() < h - 0.5)) continue;
    const int col = std::clamp(static_cast<int>(std::lround(uv.x())), 0, w - 1);
    const int row = std::clamp(static_cast<int>(std::lround(uv.y())), 0, h - 1);
    (*keypoint_pixel)[i] = row * w + col;
    windows.push_back({col, row, col + 1, row + 1});
  }
  if (whole_image) windows = {PixelWindow{0, 0, w, h}};
  MergeWindows(&windows);
  return windows;
}

// The instance mask: a pixel is box k's when the nearest surface there is owned by k and lies
// inside box k (and, with a depth check, the frame's own depth has nothing nearer). Drawn tile by
// tile, each tile read while it is in cache.
void FrameLabeler::Impl::RenderInstances(const View& view, const std::vector<PixelWindow>& windows,
                                         const std::vector<int>& keypoint_pixel,
                                         const DepthCheck* depth_check, FrameLabels* out,
                                         PassResult* pass) const {
  std::unique_ptr<DepthLookup> lookup;
  if (depth_check) lookup = std::make_unique<DepthLookup>(*depth_check, view.camera);
  pass->visible.assign(boxes.size(), Bounds{});
  pass->amodal.assign(boxes.size(), Bounds{});
  pass->keypoint_surface.assign(keypoints.size(), 0.0f);
  scene->RenderTiles(view.camera, view.world_from_camera, windows, AmodalInOnePass(),
                     &scene_tiles.local(), [&](const RasterTile& tile) {
                       LabelTile(view, tile, lookup.get(), keypoint_pixel, out, pass);
                     });
}

// One rendered tile's pixels: instances, visible and amodal bounds, depth, keypoints' surface.
void FrameLabeler::Impl::LabelTile(const View& view, const RasterTile& tile,
                                   const DepthLookup* lookup,
                                   const std::vector<int>& keypoint_pixel, FrameLabels* out,
                                   PassResult* pass) const {
  const RasterImage& image = *tile.image;
  const bool one_pass = AmodalInOnePass();
  const PixelWindow& win = tile.pixels;
  for (int row = win.row0; row < win.row1; ++row) {
    uint16_t* dst = out->instance.ptr<uint16_t>(row);
    float* depth = out->depth.empty() ? nullptr : out->depth.ptr<float>(row);
    // Runs of equal coverage bits and of equal labels go into the bounds at once.
    uint64_t run_bits = 0;
    int run_label = -1, bits_start = win.col0, label_start = win.col0;
    auto end_bits = [&](int col) {
      for (uint64_t bits = run_bits; bits != 0; bits &= bits - 1)
        pass->amodal[std::countr_zero(bits)].AddSpan(bits_start, col, row);
    };
    auto end_label = [&](int col) {
      if (run_label >= 0) pass->visible[run_label].AddSpan(label_start, col, row);
    };
    for (int col = win.col0; col < win.col1; ++col) {
      const size_t i = tile.At(row, col);
      if (depth && image.inv_depth[i] > 0) depth[col] = 1.0f / image.inv_depth[i];
      if (one_pass && image.coverage[i] != run_bits) {
        end_bits(col);
        run_bits = image.coverage[i];
        bits_start = col;
      }
      int label = image.triangle[i];  // the owner (SetTriangleValues)
      if (label >= 0) {
        const float z = 1.0f / image.inv_depth[i];
        if ((clip_to_box && !tests[label].Contains(view.Point(view.camera, col, row, z))) ||
            (lookup && lookup->MeasuredInFront(col, row, z)))
          label = -1;
        else
          dst[col] = static_cast<uint16_t>(label + 1);
      }
      if (label != run_label) {
        end_label(col);
        run_label = label;
        label_start = col;
      }
    }
    end_bits(win.col1);
    end_label(win.col1);
  }
  const int w = view.camera.width;
  for (size_t p = 0; p < keypoint_pixel.size(); ++p) {
    if (keypoint_pixel[p] < 0) continue;
    const int col = keypoint_pixel[p] % w, row = keypoint_pixel[p] / w;
    if (col < win.col0 || col >= win.col1 || row < win.row0 || row >= win.row1) continue;
    pass->keypoint_surface[p] = image.Depth(tile.At(row, col));
  }
}

// The box's own triangles alone, rendered into an image of its window only: its amodal mask.
Bounds FrameLabeler::Impl::AmodalBounds(const View& view, int k, const PixelWindow& window) const {
  Bounds amodal;
  if (!parts[k] || window.col1 <= window.col0 || window.row1 <= window.row0) return amodal;
  PinholeCamera sub = view.camera;
  sub.width = window.col1 - window.col0;
  sub.height = window.row1 - window.row0;
  sub.cx -= window.col0;
  sub.cy -= window.row0;
  RasterImage& part = part_image.local();
  part.Reset(sub.width, sub.height);
  parts[k]->Render(sub, view.world_from_camera, &part);
  for (int row = 0; row < sub.height; ++row) {
    for (int col = 0; col < sub.width; ++col) {
      const size_t i = part.Index(row, col);
      if (part.triangle[i] < 0) continue;
      if (!clip_to_box || tests[k].Contains(view.Point(sub, col, row, 1.0 / part.inv_depth[i])))
        amodal.Add(col + window.col0, row + window.row0);
    }
  }
  return amodal;
}

// A visible box: its 2D boxes and fraction from its own geometry alone (amodal: from the pass
// that drew the instances, or rendered here), truncation,
// the 3D box in the camera frame.
BoxLabel FrameLabeler::Impl::LabelBox(const View& view, int k, const Bounds& visible,
                                      const Bounds* amodal_in_pass,
                                      const PixelWindow& window) const {
  const BoxAnnotation& a = boxes[k];
  BoxLabel label;
  label.instance = k;
  label.class_id = a.class_id;
  label.visible_pixels = visible.count;
  label.visible_box = visible.Box();
  label.camera_from_box = view.camera_from_world * a.box.WorldFromBox();
  label.dimensions = a.box.dimensions;
  const auto corners = a.box.Corners();
  for (int c = 0; c < 8; ++c) {
    const Eigen::Vector3d q = view.camera_from_world * corners[c];
    label.corner_depths[c] = q.z();
    label.corners[c] =
        q.z() > 1e-6 ? view.camera.Project(q) : Eigen::Vector2d(std::nan(""), std::nan(""));
  }
  label.truncated = Truncated(view, k);
  const Bounds amodal = amodal_in_pass ? *amodal_in_pass : AmodalBounds(view, k, window);
  label.amodal_pixels = std::max(amodal.count, label.visible_pixels);
  label.amodal_box = amodal.count > 0 ? amodal.Box() : label.visible_box;
  label.visible_fraction = double(label.visible_pixels) / double(label.amodal_pixels);
  return label;
}

// Whether box k's geometry (in the box, or all it owns without clipping) reaches beyond the
// image. When the region holding all of it projects inside, none of it can: no vertex is looked at.
bool FrameLabeler::Impl::Truncated(const View& view, int k) const {
  const int w = view.camera.width, h = view.camera.height;
  auto outside = [&](const Eigen::Vector3d& world) {
    const Eigen::Vector3d q = view.camera_from_world * world;
    const Eigen::Vector2d uv = q.z() > 1e-6 ? view.camera.Project(q) : Eigen::Vector2d(-1, -1);
    return uv.x() < -0.5 || uv.y() < -0.5 || uv.x() >= w - 0.5 || uv.y() >= h - 0.5;
  };
  const auto corners = (clip_to_box ? boxes[k].box : regions[k]).Corners();
  if (std::none_of(corners.begin(), corners.end(), outside)) return false;
  const auto& vertices = clip_to_box ? in_box_vertices[k] : part_vertices[k];
  return std::any_of(vertices.begin(), vertices.end(), outside);
}

// Keypoints, hidden when the rendered surface at their pixel is in front of them.
std::vector<KeypointLabel> FrameLabeler::Impl::LabelKeypoints(
    const View& view, const std::vector<Eigen::Vector3d>& keypoint_camera,
    const std::vector<int>& keypoint_pixel, const std::vector<float>& surface_z,
    double tolerance_m) const {
  std::vector<KeypointLabel> out;
  for (int i = 0; i < static_cast<int>(keypoints.size()); ++i) {
    KeypointLabel label;
    label.index = i;
    label.class_id = keypoints[i].class_id;
    const Eigen::Vector3d& q = keypoint_camera[i];
    label.depth = q.z();
    if (q.z() > 1e-6) {
      label.pixel = view.camera.Project(q);
      label.in_image = keypoint_pixel[i] >= 0;  // LabelWindows decided it
      if (label.in_image) {
        const float z = surface_z[i];
        label.visible = z <= 0 || z >= q.z() - tolerance_m;
      }
    }
    out.push_back(label);
  }
  return out;
}

// Rectangles: their four corners, when all are in front of the camera.
std::vector<RectangleLabel> FrameLabeler::Impl::LabelRectangles(const View& view) const {
  std::vector<RectangleLabel> out;
  for (int i = 0; i < static_cast<int>(rectangles.size()); ++i) {
    const RectangleAnnotation& r = rectangles[i];
    RectangleLabel label;
    label.index = i;
    label.class_id = r.class_id;
    label.in_front = true;
    const double sx[4] = {-1, 1, 1, -1}, sy[4] = {-1, -1, 1, 1};
    for (int c = 0; c < 4; ++c) {
      const Eigen::Vector3d world =
          r.center +
          r.rotation * Eigen::Vector3d(sx[c] * r.size.x() / 2, sy[c] * r.size.y() / 2, 0);
      const Eigen::Vector3d q = view.camera_from_world * world;
      if (q.z() <= 1e-6) {
        label.in_front = false;
        break;
      }
      label.corners[c] = view.camera.Project(q);
    }
    if (label.in_front) out.push_back(label);
  }
  return out;
}

FrameLabels FrameLabeler::Label(const PinholeCamera& camera, const Rigid3d& world_from_camera,
                                const DepthCheck* depth_check) const {
  const Impl& m = *impl_;
  const Impl::View view(camera, world_from_camera);
  FrameLabels out;
  out.instance = cv::Mat::zeros(camera.height, camera.width, CV_16UC1);
  if (output_depth) out.depth = cv::Mat::zeros(camera.height, camera.width, CV_32FC1);
  std::vector<PixelWindow> box_window;
  std::vector<Eigen::Vector3d> keypoint_camera;
  std::vector<int> keypoint_pixel;
  const std::vector<PixelWindow> windows =
      m.LabelWindows(view, output_depth, &box_window, &keypoint_camera, &keypoint_pixel);
  Impl::PassResult pass;
  m.RenderInstances(view, windows, keypoint_pixel, depth_check, &out, &pass);
  const bool one_pass = m.AmodalInOnePass();
  for (size_t k = 0; k < m.boxes.size(); ++k)
    if (pass.visible[k].count > 0)
      out.boxes.push_back(m.LabelBox(view, static_cast<int>(k), pass.visible[k],
                                     one_pass ? &pass.amodal[k] : nullptr, box_window[k]));
  out.keypoints = m.LabelKeypoints(view, keypoint_camera, keypoint_pixel, pass.keypoint_surface,
                                   keypoint_tolerance_m);
  out.rectangles = m.LabelRectangles(view);
  return out;
}

void RecountVisible(const cv::Mat& instance, const cv::Rect& window, uint16_t id, BoxLabel* box) {
  long long count = 0;
  int x0 = instance.cols, y0 = instance.rows, x1 = -1, y1 = -1;
  for (int r = window.y; r < window.y + window.height; ++r) {
    const uint16_t* p = instance.ptr<uint16_t>(r);
    for (int c = window.x; c < window.x + window.width; ++c) {
      if (p[c] != id) continue;
      ++count;
      x0 = std::min(x0, c);
      x1 = std::max(x1, c);
      y0 = std::min(y0, r);
      y1 = std::max(y1, r);
    }
  }
  box->visible_pixels = count;
  box->visible_box = count > 0 ? PixelBox{x0, y0, x1 + 1, y1 + 1} : PixelBox{};
  // The amodal mask holds the visible one: a snap that widened the object widens it too.
  box->amodal_pixels = std::max(box->amodal_pixels, count);
  if (count > 0) {
    const PixelBox& v = box->visible_box;
    PixelBox& a = box->amodal_box;
    a = a.Empty() ? v
                  : PixelBox{std::min(a.x_min, v.x_min), std::min(a.y_min, v.y_min),
                             std::max(a.x_max, v.x_max), std::max(a.y_max, v.y_max)};
  }
  box->visible_fraction = box->amodal_pixels > 0 ? double(count) / double(box->amodal_pixels) : 0.0;
}

cv::Rect VisibleRect(const BoxLabel& box) {
  const PixelBox& v = box.visible_box;
  return {v.x_min, v.y_min, v.x_max - v.x_min, v.y_max - v.y_min};
}

void AddChanged(uint16_t label, const cv::Rect& rect, ChangedRects* changed) {
  auto [it, added] = changed->emplace(label, rect);
  if (!added) it->second |= rect;
}

void RecountChanged(const ChangedRects& changed, FrameLabels* labels) {
  for (BoxLabel& box : labels->boxes) {
    const auto it = changed.find(static_cast<uint16_t>(box.instance + 1));
    if (it == changed.end()) continue;
    RecountVisible(labels->instance, it->second | VisibleRect(box), it->first, &box);
  }
}

}  // namespace scenelabel

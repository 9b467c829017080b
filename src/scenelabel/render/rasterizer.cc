#include "scenelabel/render/rasterizer.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <unordered_map>

#include "scenelabel/util/error.h"

namespace scenelabel {
namespace {

constexpr int kSubBits = 4;  // 1/16 pixel
constexpr int64_t kSub = 1 << kSubBits;
constexpr int64_t kMaxCoord = int64_t{1} << 27;  // keeps edge products inside int64
constexpr float kChunkSize = 0.25f;              // metres

// Floor and ceiling of a / 16 (arithmetic shifts floor negative values too).
int64_t FloorSub(int64_t a) { return a >> kSubBits; }
int64_t CeilSub(int64_t a) { return (a + kSub - 1) >> kSubBits; }

struct ScreenVertex {
  int64_t x, y;  // subpixels
};

// 1/z over the image as a plane: inv_z(u, v) = a * u + b * v + c (exact for a planar triangle).
struct InvDepthPlane {
  double a = 0, b = 0, c = 0;
};

// The triangle's plane n . p = d in the camera frame gives 1/z = n . ((u-cx)/fx, (v-cy)/fy, 1) / d.
bool MakeInvDepthPlane(const Eigen::Vector3f& p0, const Eigen::Vector3f& p1,
                       const Eigen::Vector3f& p2, const PinholeCamera& camera, InvDepthPlane* out) {
  const Eigen::Vector3d q0 = p0.cast<double>();
  const Eigen::Vector3d n = (p1.cast<double>() - q0).cross(p2.cast<double>() - q0);
  const double d = n.dot(q0);
  if (!(std::abs(d) > 1e-18)) return false;  // seen edge-on
  const double inv_d = 1.0 / d;
  const double a = n.x() / camera.fx * inv_d, b = n.y() / camera.fy * inv_d;
  out->a = a;
  out->b = b;
  out->c = n.z() * inv_d - a * camera.cx - b * camera.cy;
  return true;
}

// The triangle in the camera frame, whose 1/z plane is computed only once a pixel is covered
// (most triangles of a fine mesh cover none or few pixel centres).
struct LazyPlane {
  const Eigen::Vector3f* p[3];
  const PinholeCamera* camera;
  InvDepthPlane plane;
  int state = 0;  // 0 = not computed, 1 = valid, -1 = degenerate
  bool Get() {
    if (state == 0) state = MakeInvDepthPlane(*p[0], *p[1], *p[2], *camera, &plane) ? 1 : -1;
    return state > 0;
  }
};

void FillTriangle(ScreenVertex a, ScreenVertex b, ScreenVertex c, LazyPlane* lazy, int32_t id,
                  const PixelWindow& win, RasterImage* out) {
  // Pixel centres inside the bounds first: most small triangles stop here.
  const int64_t min_x = std::min({a.x, b.x, c.x}), max_x = std::max({a.x, b.x, c.x});
  const int64_t min_y = std::min({a.y, b.y, c.y}), max_y = std::max({a.y, b.y, c.y});
  const int64_t col0 = std::max<int64_t>(CeilSub(min_x), win.col0);
  const int64_t col1 = std::min<int64_t>(FloorSub(max_x) + 1, win.col1);
  const int64_t row0 = std::max<int64_t>(CeilSub(min_y), win.row0);
  const int64_t row1 = std::min<int64_t>(FloorSub(max_y) + 1, win.row1);
  if (col0 >= col1 || row0 >= row1) return;
  const int64_t area = (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
  if (area == 0) return;
  if (area < 0) std::swap(b, c);

  // Edge i is opposite vertex i; E_i(p) = cross(v_{i+2} - v_{i+1}, p - v_{i+1}) >= 0 inside.
  const ScreenVertex* v[3] = {&a, &b, &c};
  int64_t e_row[3], step_x[3], step_y[3], bias[3];
  const int64_t px = col0 * kSub, py = row0 * kSub;
  for (int i = 0; i < 3; ++i) {
    const ScreenVertex& p = *v[(i + 1) % 3];
    const ScreenVertex& q = *v[(i + 2) % 3];
    const int64_t dx = q.x - p.x, dy = q.y - p.y;
    e_row[i] = dx * (py - p.y) - dy * (px - p.x);
    step_x[i] = -dy * kSub;
    step_y[i] = dx * kSub;
    // Fill rule: of the two triangles sharing an edge, exactly one sees it with dy > 0 or with
    // dy == 0 and dx < 0; that one owns pixel centres lying on the edge.
    const bool owns = dy > 0 || (dy == 0 && dx < 0);
    bias[i] = owns ? 0 : -1;
  }
  for (int64_t row = row0; row < row1; ++row) {
    int64_t e0 = e_row[0], e1 = e_row[1], e2 = e_row[2];
    bool started = false;
    double iz = 0, step = 0;
    float* depth = out->inv_depth.data() + out->Index(static_cast<int>(row), 0);
    int32_t* tri = out->triangle.data() + out->Index(static_cast<int>(row), 0);
    for (int64_t col = col0; col < col1; ++col) {
      if ((e0 + bias[0]) >= 0 && (e1 + bias[1]) >= 0 && (e2 + bias[2]) >= 0) {
        if (!started) {
          if (!lazy->Get()) return;
          const InvDepthPlane& plane = lazy->plane;
          iz = plane.a * static_cast<double>(col) + plane.b * static_cast<double>(row) + plane.c;
          step = plane.a;
          started = true;
        }
        if (static_cast<float>(iz) > depth[col]) {
          depth[col] = static_cast<float>(iz);
          tri[col] = id;
        }
      }
      e0 += step_x[0];
      e1 += step_x[1];
      e2 += step_x[2];
      iz += step;
    }
    e_row[0] += step_y[0];
    e_row[1] += step_y[1];
    e_row[2] += step_y[2];
  }
}

struct Projector {
  const PinholeCamera& camera;
  bool operator()(const Eigen::Vector3f& p, ScreenVertex* s) const {
    const double x = (camera.fx * p.x() / p.z() + camera.cx) * kSub;
    const double y = (camera.fy * p.y() / p.z() + camera.cy) * kSub;
    if (!(std::abs(x) < kMaxCoord && std::abs(y) < kMaxCoord)) return false;
    s->x = std::llrint(x);  // round to nearest (ties to even); cheaper than llround
    s->y = std::llrint(y);
    return true;
  }
};

// Clips a camera-frame triangle against z >= near and fills the 1 or 2 resulting triangles.
void ClipAndFill(const Eigen::Vector3f (&p)[3], int32_t id, const Projector& project,
                 const PixelWindow& win, RasterImage* out) {
  constexpr float n = Rasterizer::kNearPlane;
  Eigen::Vector3f poly[4];
  int count = 0;
  for (int i = 0; i < 3; ++i) {
    const Eigen::Vector3f& s = p[i];
    const Eigen::Vector3f& e = p[(i + 1) % 3];
    const bool s_in = s.z() >= n, e_in = e.z() >= n;
    if (s_in) poly[count++] = s;
    if (s_in != e_in) {
      const float t = (n - s.z()) / (e.z() - s.z());
      Eigen::Vector3f q = s + t * (e - s);
      q.z() = n;
      poly[count++] = q;
    }
  }
  if (count < 3) return;
  LazyPlane plane{{&p[0], &p[1], &p[2]}, &project.camera, {}, 0};
  ScreenVertex s[4];
  for (int i = 0; i < count; ++i)
    if (!project(poly[i], &s[i])) return;
  FillTriangle(s[0], s[1], s[2], &plane, id, win, out);
  if (count == 4) FillTriangle(s[0], s[2], s[3], &plane, id, win, out);
}

}  // namespace

void RasterImage::Reset(int w, int h) {
  width = w;
  height = h;
  const size_t n = static_cast<size_t>(w) * h;
  inv_depth.resize(n);
  triangle.resize(n);
  std::fill(inv_depth.begin(), inv_depth.end(), 0.0f);
  std::fill(triangle.begin(), triangle.end(), -1);
}

void RasterImage::Clear(const PixelWindow& window) {
  for (int row = window.row0; row < window.row1; ++row) {
    std::fill_n(inv_depth.begin() + static_cast<long>(Index(row, window.col0)),
                window.col1 - window.col0, 0.0f);
    std::fill_n(triangle.begin() + static_cast<long>(Index(row, window.col0)),
                window.col1 - window.col0, -1);
  }
}

Rasterizer::Rasterizer(const Mesh& mesh) {
  num_triangles_ = mesh.triangles.size();
  struct CellHash {
    size_t operator()(const Eigen::Vector3i& c) const {
      return static_cast<size_t>(c.x()) * 73856093u ^ static_cast<size_t>(c.y()) * 19349663u ^
             static_cast<size_t>(c.z()) * 83492791u;
    }
  };
  std::unordered_map<Eigen::Vector3i, int, CellHash> cell_to_chunk;
  std::vector<std::unordered_map<int, int>> local_index;
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    const Eigen::Vector3i& tri = mesh.triangles[t];
    const Eigen::Vector3f centroid =
        (mesh.vertices[tri.x()] + mesh.vertices[tri.y()] + mesh.vertices[tri.z()]) / 3.0f;
    if (!centroid.allFinite()) continue;
    const Eigen::Vector3i cell = (centroid / kChunkSize).array().floor().cast<int>();
    auto [it, added] = cell_to_chunk.try_emplace(cell, static_cast<int>(chunks_.size()));
    if (added) {
      chunks_.emplace_back();
      local_index.emplace_back();
    }
    Chunk& chunk = chunks_[it->second];
    auto& index = local_index[it->second];
    Eigen::Vector3i local;
    for (int k = 0; k < 3; ++k) {
      auto [v, fresh] = index.try_emplace(tri[k], static_cast<int>(chunk.vertices.size()));
      if (fresh) chunk.vertices.push_back(mesh.vertices[tri[k]]);
      local[k] = v->second;
    }
    chunk.triangles.push_back(local);
    chunk.ids.push_back(static_cast<int32_t>(t));
  }
  for (Chunk& chunk : chunks_) {
    chunk.lo = chunk.hi = chunk.vertices.front();
    for (const Eigen::Vector3f& v : chunk.vertices) {
      chunk.lo = chunk.lo.cwiseMin(v);
      chunk.hi = chunk.hi.cwiseMax(v);
    }
  }
}

void Rasterizer::SetTriangleValues(const std::vector<int32_t>& values) {
  SL_CHECK(values.size() == num_triangles_);
  for (Chunk& chunk : chunks_)
    for (int32_t& id : chunk.ids) id = values[id];
}

void Rasterizer::Render(const PinholeCamera& camera, const Rigid3d& world_from_camera,
                        RasterImage* out, const PixelWindow* window) const {
  PixelWindow win{0, 0, camera.width, camera.height};
  if (window) win = *window;
  Render(camera, world_from_camera, out, std::vector<PixelWindow>{win});
}

void Rasterizer::Render(const PinholeCamera& camera, const Rigid3d& world_from_camera,
                        RasterImage* out, const std::vector<PixelWindow>& windows) const {
  SL_CHECK(out->width == camera.width && out->height == camera.height);
  // Each window clipped to the image, with its frustum as half-spaces a . p >= 0 in the camera
  // frame (plus z >= near).
  struct Window {
    PixelWindow pixels;
    Eigen::Vector3f planes[4];
  };
  const float fx = static_cast<float>(camera.fx), fy = static_cast<float>(camera.fy);
  const float cx = static_cast<float>(camera.cx), cy = static_cast<float>(camera.cy);
  std::vector<Window> wins;
  for (const PixelWindow& w : windows) {
    Window win;
    win.pixels = {std::max(0, w.col0), std::max(0, w.row0), std::min(camera.width, w.col1),
                  std::min(camera.height, w.row1)};
    if (win.pixels.col0 >= win.pixels.col1 || win.pixels.row0 >= win.pixels.row1) continue;
    win.planes[0] = {fx, 0, cx - (win.pixels.col0 - 0.5f)};
    win.planes[1] = {-fx, 0, (win.pixels.col1 - 0.5f) - cx};
    win.planes[2] = {0, fy, cy - (win.pixels.row0 - 0.5f)};
    win.planes[3] = {0, -fy, (win.pixels.row1 - 0.5f) - cy};
    wins.push_back(win);
  }
  if (wins.empty()) return;
  const Rigid3d camera_from_world = world_from_camera.Inverse();
  const Eigen::Matrix3f R = camera_from_world.rotation.toRotationMatrix().cast<float>();
  const Eigen::Vector3f T = camera_from_world.translation.cast<float>();
  const Projector project{camera};
  std::vector<Eigen::Vector3f> cam;
  std::vector<ScreenVertex> screen;
  std::vector<char> projected;
  std::vector<const PixelWindow*> hit;
  for (const Chunk& chunk : chunks_) {
    // The windows the chunk's bounds may reach; the vertices are transformed once for all.
    Eigen::Vector3f corners[8];
    bool all_behind = true;
    for (int c = 0; c < 8; ++c) {
      const Eigen::Vector3f w(c & 1 ? chunk.hi.x() : chunk.lo.x(),
                              c & 2 ? chunk.hi.y() : chunk.lo.y(),
                              c & 4 ? chunk.hi.z() : chunk.lo.z());
      corners[c] = R * w + T;
      all_behind = all_behind && corners[c].z() < kNearPlane;
    }
    if (all_behind) continue;
    hit.clear();
    for (const Window& win : wins) {
      bool culled = false;
      for (int p = 0; p < 4 && !culled; ++p) {
        bool all_out = true;
        for (const auto& q : corners) all_out = all_out && win.planes[p].dot(q) < 0;
        culled = all_out;
      }
      if (!culled) hit.push_back(&win.pixels);
    }
    if (hit.empty()) continue;
    const size_t n = chunk.vertices.size();
    cam.resize(n);
    screen.resize(n);
    projected.resize(n);
    for (size_t i = 0; i < n; ++i) {
      cam[i] = R * chunk.vertices[i] + T;
      projected[i] = cam[i].z() >= kNearPlane && project(cam[i], &screen[i]);
    }
    for (size_t t = 0; t < chunk.triangles.size(); ++t) {
      const Eigen::Vector3i& tri = chunk.triangles[t];
      const int32_t id = chunk.ids[t] + triangle_offset;
      if (projected[tri.x()] && projected[tri.y()] && projected[tri.z()]) {
        LazyPlane plane{{&cam[tri.x()], &cam[tri.y()], &cam[tri.z()]}, &camera, {}, 0};
        for (const PixelWindow* win : hit)
          FillTriangle(screen[tri.x()], screen[tri.y()], screen[tri.z()], &plane, id, *win, out);
      } else {
        const Eigen::Vector3f p[3] = {cam[tri.x()], cam[tri.y()], cam[tri.z()]};
        if (p[0].z() < kNearPlane && p[1].z() < kNearPlane && p[2].z() < kNearPlane) continue;
        for (const PixelWindow* win : hit) ClipAndFill(p, id, project, *win, out);
      }
    }
  }
}

}  // namespace scenelabel

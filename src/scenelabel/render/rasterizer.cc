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
// Tiles of RenderTiles: 64 x 64 pixels of depth, id and coverage are 64 KB, which stay in cache.
constexpr int kTileSize = 64;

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

// What a triangle writes: its id where it is nearest, and (kCoverage) its coverage bits wherever
// it covers a pixel centre.
struct TriangleMark {
  int32_t id = -1;
  uint64_t bits = 0;
};

// Where FillTriangle writes: an image whose pixel (0, 0) is pixel (col0, row0) of the view (a
// tile of it, or the whole view).
struct Target {
  RasterImage* image;
  int col0 = 0, row0 = 0;
};

template <bool kCoverage>
void FillTriangle(ScreenVertex a, ScreenVertex b, ScreenVertex c, LazyPlane* lazy,
                  TriangleMark mark, const PixelWindow& win, const Target& out) {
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
    // Pixel col of this row is element row_start + col of the target's arrays.
    const ptrdiff_t row_start =
        static_cast<ptrdiff_t>(row - out.row0) * out.image->width - out.col0;
    float* depth = out.image->inv_depth.data();
    int32_t* tri = out.image->triangle.data();
    uint64_t* cover = kCoverage ? out.image->coverage.data() : nullptr;
    for (int64_t col = col0; col < col1; ++col) {
      const ptrdiff_t i = row_start + col;
      if ((e0 + bias[0]) >= 0 && (e1 + bias[1]) >= 0 && (e2 + bias[2]) >= 0) {
        if (!started) {
          if (!lazy->Get()) return;
          const InvDepthPlane& plane = lazy->plane;
          iz = plane.a * static_cast<double>(col) + plane.b * static_cast<double>(row) + plane.c;
          step = plane.a;
          started = true;
        }
        if constexpr (kCoverage) cover[i] |= mark.bits;
        if (static_cast<float>(iz) > depth[i]) {
          depth[i] = static_cast<float>(iz);
          tri[i] = mark.id;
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

// Clips a camera-frame triangle against z >= near: the polygon (3 or 4 points, a fan from the
// first), or fewer than 3 points when nothing is in front.
int ClipToNearPlane(const Eigen::Vector3f (&p)[3], Eigen::Vector3f (&poly)[4]) {
  constexpr float n = Rasterizer::kNearPlane;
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
  return count;
}

// Clips a camera-frame triangle against z >= near and fills the 1 or 2 resulting triangles.
template <bool kCoverage>
void ClipAndFill(const Eigen::Vector3f (&p)[3], TriangleMark mark, const Projector& project,
                 const PixelWindow& win, const Target& out) {
  Eigen::Vector3f poly[4];
  const int count = ClipToNearPlane(p, poly);
  if (count < 3) return;
  LazyPlane plane{{&p[0], &p[1], &p[2]}, &project.camera, {}, 0};
  ScreenVertex s[4];
  for (int i = 0; i < count; ++i)
    if (!project(poly[i], &s[i])) return;
  FillTriangle<kCoverage>(s[0], s[1], s[2], &plane, mark, win, out);
  if (count == 4) FillTriangle<kCoverage>(s[0], s[2], s[3], &plane, mark, win, out);
}

// One chunk's triangles with its vertices in the camera frame and on the screen.
struct ChunkView {
  const std::vector<Eigen::Vector3i>& triangles;
  const std::vector<int32_t>& ids;
  const std::vector<uint64_t>& coverage;  // empty unless kCoverage
  const Eigen::Vector3f* cam;
  const ScreenVertex* screen;
  const char* projected;  // in front of the near plane and on the screen
};

template <bool kCoverage>
void DrawTriangles(const ChunkView& chunk, int32_t offset,
                   const std::vector<const PixelWindow*>& hit, const Projector& project,
                   const Target& out) {
  const Eigen::Vector3f* cam = chunk.cam;
  const ScreenVertex* screen = chunk.screen;
  for (size_t t = 0; t < chunk.triangles.size(); ++t) {
    const Eigen::Vector3i& tri = chunk.triangles[t];
    TriangleMark mark{chunk.ids[t] + offset, 0};
    if constexpr (kCoverage) mark.bits = chunk.coverage[t];
    if (chunk.projected[tri.x()] && chunk.projected[tri.y()] && chunk.projected[tri.z()]) {
      LazyPlane plane{{&cam[tri.x()], &cam[tri.y()], &cam[tri.z()]}, &project.camera, {}, 0};
      for (const PixelWindow* win : hit)
        FillTriangle<kCoverage>(screen[tri.x()], screen[tri.y()], screen[tri.z()], &plane, mark,
                                *win, out);
    } else {
      const Eigen::Vector3f p[3] = {cam[tri.x()], cam[tri.y()], cam[tri.z()]};
      if (p[0].z() < Rasterizer::kNearPlane && p[1].z() < Rasterizer::kNearPlane &&
          p[2].z() < Rasterizer::kNearPlane)
        continue;
      for (const PixelWindow* win : hit) ClipAndFill<kCoverage>(p, mark, project, *win, out);
    }
  }
}

// A window clipped to the image, with its frustum as half-spaces a . p >= 0 in the camera frame.
struct FrustumWindow {
  PixelWindow pixels;
  Eigen::Vector3f planes[4];
};

std::vector<FrustumWindow> FrustumWindows(const PinholeCamera& camera,
                                          const std::vector<PixelWindow>& windows) {
  const float fx = static_cast<float>(camera.fx), fy = static_cast<float>(camera.fy);
  const float cx = static_cast<float>(camera.cx), cy = static_cast<float>(camera.cy);
  std::vector<FrustumWindow> wins;
  for (const PixelWindow& w : windows) {
    FrustumWindow win;
    win.pixels = {std::max(0, w.col0), std::max(0, w.row0), std::min(camera.width, w.col1),
                  std::min(camera.height, w.row1)};
    if (win.pixels.col0 >= win.pixels.col1 || win.pixels.row0 >= win.pixels.row1) continue;
    win.planes[0] = {fx, 0, cx - (win.pixels.col0 - 0.5f)};
    win.planes[1] = {-fx, 0, (win.pixels.col1 - 0.5f) - cx};
    win.planes[2] = {0, fy, cy - (win.pixels.row0 - 0.5f)};
    win.planes[3] = {0, -fy, (win.pixels.row1 - 0.5f) - cy};
    wins.push_back(win);
  }
  return wins;
}

// The windows that a chunk's bounds may reach (none when it is behind the camera).
void WindowsReached(const Eigen::Vector3f& lo, const Eigen::Vector3f& hi, const Eigen::Matrix3f& R,
                    const Eigen::Vector3f& T, const std::vector<FrustumWindow>& wins,
                    std::vector<const PixelWindow*>* hit) {
  hit->clear();
  Eigen::Vector3f corners[8];
  bool all_behind = true;
  for (int c = 0; c < 8; ++c) {
    const Eigen::Vector3f w(c & 1 ? hi.x() : lo.x(), c & 2 ? hi.y() : lo.y(),
                            c & 4 ? hi.z() : lo.z());
    corners[c] = R * w + T;
    all_behind = all_behind && corners[c].z() < Rasterizer::kNearPlane;
  }
  if (all_behind) return;
  for (const FrustumWindow& win : wins) {
    bool culled = false;
    for (int p = 0; p < 4 && !culled; ++p) {
      bool all_out = true;
      for (const auto& q : corners) all_out = all_out && win.planes[p].dot(q) < 0;
      culled = all_out;
    }
    if (!culled) hit->push_back(&win.pixels);
  }
}

PixelWindow Intersection(const PixelWindow& a, const PixelWindow& b) {
  return {std::max(a.col0, b.col0), std::max(a.row0, b.row0), std::min(a.col1, b.col1),
          std::min(a.row1, b.row1)};
}
bool Empty(const PixelWindow& w) { return w.col0 >= w.col1 || w.row0 >= w.row1; }

}  // namespace

void RasterImage::Reset(int w, int h, bool with_coverage) {
  width = w;
  height = h;
  const size_t n = static_cast<size_t>(w) * h;
  inv_depth.resize(n);
  triangle.resize(n);
  std::fill(inv_depth.begin(), inv_depth.end(), 0.0f);
  std::fill(triangle.begin(), triangle.end(), -1);
  coverage.assign(with_coverage ? n : 0, 0);
}

void RasterImage::Clear(const PixelWindow& window) {
  for (int row = window.row0; row < window.row1; ++row) {
    std::fill_n(inv_depth.begin() + static_cast<long>(Index(row, window.col0)),
                window.col1 - window.col0, 0.0f);
    std::fill_n(triangle.begin() + static_cast<long>(Index(row, window.col0)),
                window.col1 - window.col0, -1);
    if (!coverage.empty())
      std::fill_n(coverage.begin() + static_cast<long>(Index(row, window.col0)),
                  window.col1 - window.col0, uint64_t{0});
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
    chunk.source.push_back(static_cast<int32_t>(t));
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
    for (size_t t = 0; t < chunk.ids.size(); ++t) chunk.ids[t] = values[chunk.source[t]];
}

void Rasterizer::SetTriangleCoverage(const std::vector<uint64_t>& bits) {
  SL_CHECK(bits.size() == num_triangles_);
  for (Chunk& chunk : chunks_) {
    chunk.coverage.resize(chunk.ids.size());
    for (size_t t = 0; t < chunk.ids.size(); ++t) chunk.coverage[t] = bits[chunk.source[t]];
  }
}

namespace {

// A chunk's vertices in the camera frame and on the screen (`projected`: in front of the near
// plane and inside the snapping range).
void TransformVertices(const std::vector<Eigen::Vector3f>& vertices, const Eigen::Matrix3f& R,
                       const Eigen::Vector3f& T, const Projector& project, Eigen::Vector3f* cam,
                       ScreenVertex* screen, char* projected) {
  for (size_t i = 0; i < vertices.size(); ++i) {
    cam[i] = R * vertices[i] + T;
    projected[i] =
        cam[i].z() >= Rasterizer::kNearPlane && project(cam[i], &screen[i]) ? char{1} : char{0};
  }
}

}  // namespace

void Rasterizer::Render(const PinholeCamera& camera, const Rigid3d& world_from_camera,
                        RasterImage* out, const PixelWindow* window) const {
  PixelWindow win{0, 0, camera.width, camera.height};
  if (window) win = *window;
  Render(camera, world_from_camera, out, std::vector<PixelWindow>{win});
}

void Rasterizer::Render(const PinholeCamera& camera, const Rigid3d& world_from_camera,
                        RasterImage* out, const std::vector<PixelWindow>& windows) const {
  SL_CHECK(out->width == camera.width && out->height == camera.height);
  const std::vector<FrustumWindow> wins = FrustumWindows(camera, windows);
  if (wins.empty()) return;
  const Rigid3d camera_from_world = world_from_camera.Inverse();
  const Eigen::Matrix3f R = camera_from_world.rotation.toRotationMatrix().cast<float>();
  const Eigen::Vector3f T = camera_from_world.translation.cast<float>();
  const Projector project{camera};
  const Target target{out, 0, 0};
  std::vector<Eigen::Vector3f> cam;
  std::vector<ScreenVertex> screen;
  std::vector<char> projected;
  std::vector<const PixelWindow*> hit;
  for (const Chunk& chunk : chunks_) {
    WindowsReached(chunk.lo, chunk.hi, R, T, wins, &hit);
    if (hit.empty()) continue;
    const size_t n = chunk.vertices.size();
    cam.resize(n);
    screen.resize(n);
    projected.resize(n);
    TransformVertices(chunk.vertices, R, T, project, cam.data(), screen.data(), projected.data());
    const ChunkView view{chunk.triangles, chunk.ids,     chunk.coverage,
                         cam.data(),      screen.data(), projected.data()};
    if (!out->coverage.empty() && !chunk.coverage.empty())
      DrawTriangles<true>(view, triangle_offset, hit, project, target);
    else
      DrawTriangles<false>(view, triangle_offset, hit, project, target);
  }
}

// The view's triangles, binned into square tiles of the image.
struct TileScratch::Impl {
  struct Triangle {
    int32_t v[3];        // screen vertices
    int32_t plane = -1;  // first of three cam entries spanning its plane; -1: those of v
    TriangleMark mark;
    int16_t tile_x0, tile_y0, tile_x1, tile_y1;  // the tiles its pixel bounds meet, inclusive
  };
  std::vector<Eigen::Vector3f> cam;
  std::vector<ScreenVertex> screen;
  std::vector<char> projected;
  std::vector<Triangle> triangles;
  std::vector<uint32_t> tile_start,
      tile_items;  // triangles of tile t: items [start[t], start[t+1])
  RasterImage tile;
  int tiles_x = 0, tiles_y = 0;

  // Bins triangle (a, b, c) when a pixel centre of `bounds` may lie in it.
  void Add(int32_t a, int32_t b, int32_t c, int32_t plane, TriangleMark mark,
           const PixelWindow& bounds);
  // Near-plane crossing triangle p: its clipped fan, whose 1/z plane stays p's.
  void AddClipped(const Eigen::Vector3f (&p)[3], TriangleMark mark, const Projector& project,
                  const PixelWindow& bounds);
  void Sort();
  template <bool kCoverage>
  void DrawTile(const PixelWindow& rect, const std::vector<PixelWindow>& parts,
                const PinholeCamera& camera);
};

TileScratch::TileScratch() : impl(std::make_unique<Impl>()) {}
TileScratch::~TileScratch() = default;

void TileScratch::Impl::Add(int32_t a, int32_t b, int32_t c, int32_t plane, TriangleMark mark,
                            const PixelWindow& bounds) {
  const ScreenVertex &sa = screen[a], &sb = screen[b], &sc = screen[c];
  const int64_t col0 = std::max<int64_t>(CeilSub(std::min({sa.x, sb.x, sc.x})), bounds.col0);
  const int64_t col1 = std::min<int64_t>(FloorSub(std::max({sa.x, sb.x, sc.x})) + 1, bounds.col1);
  const int64_t row0 = std::max<int64_t>(CeilSub(std::min({sa.y, sb.y, sc.y})), bounds.row0);
  const int64_t row1 = std::min<int64_t>(FloorSub(std::max({sa.y, sb.y, sc.y})) + 1, bounds.row1);
  if (col0 >= col1 || row0 >= row1) return;
  triangles.push_back({{a, b, c},
                       plane,
                       mark,
                       static_cast<int16_t>(col0 / kTileSize),
                       static_cast<int16_t>(row0 / kTileSize),
                       static_cast<int16_t>((col1 - 1) / kTileSize),
                       static_cast<int16_t>((row1 - 1) / kTileSize)});
}

void TileScratch::Impl::AddClipped(const Eigen::Vector3f (&p)[3], TriangleMark mark,
                                   const Projector& project, const PixelWindow& bounds) {
  Eigen::Vector3f poly[4];
  const int count = ClipToNearPlane(p, poly);
  if (count < 3) return;
  ScreenVertex s[4];
  for (int i = 0; i < count; ++i)
    if (!project(poly[i], &s[i])) return;
  const auto plane = static_cast<int32_t>(cam.size());
  for (const Eigen::Vector3f& q : p) {
    cam.push_back(q);
    screen.push_back({});
    projected.push_back(0);
  }
  const auto first = static_cast<int32_t>(cam.size());
  for (int i = 0; i < count; ++i) {
    cam.push_back(poly[i]);
    screen.push_back(s[i]);
    projected.push_back(1);
  }
  Add(first, first + 1, first + 2, plane, mark, bounds);
  if (count == 4) Add(first, first + 2, first + 3, plane, mark, bounds);
}

void TileScratch::Impl::Sort() {
  const size_t num_tiles = static_cast<size_t>(tiles_x) * tiles_y;
  tile_start.assign(num_tiles + 1, 0);
  for (const Triangle& t : triangles)
    for (int ty = t.tile_y0; ty <= t.tile_y1; ++ty)
      for (int tx = t.tile_x0; tx <= t.tile_x1; ++tx) ++tile_start[ty * tiles_x + tx + 1];
  for (size_t i = 0; i < num_tiles; ++i) tile_start[i + 1] += tile_start[i];
  tile_items.resize(tile_start.back());
  std::vector<uint32_t> cursor(tile_start.begin(), tile_start.end() - 1);
  for (size_t i = 0; i < triangles.size(); ++i) {
    const Triangle& t = triangles[i];
    for (int ty = t.tile_y0; ty <= t.tile_y1; ++ty)
      for (int tx = t.tile_x0; tx <= t.tile_x1; ++tx)
        tile_items[cursor[ty * tiles_x + tx]++] = static_cast<uint32_t>(i);
  }
}

template <bool kCoverage>
void TileScratch::Impl::DrawTile(const PixelWindow& rect, const std::vector<PixelWindow>& parts,
                                 const PinholeCamera& camera) {
  tile.Clear({0, 0, rect.col1 - rect.col0, rect.row1 - rect.row0});
  const Target target{&tile, rect.col0, rect.row0};
  const size_t t = static_cast<size_t>(rect.row0 / kTileSize) * tiles_x + rect.col0 / kTileSize;
  for (uint32_t k = tile_start[t]; k < tile_start[t + 1]; ++k) {
    const Triangle& tri = triangles[tile_items[k]];
    // The 1/z plane through its own vertices, or the unclipped triangle's (clipped fans).
    const bool own = tri.plane < 0;
    const Eigen::Vector3f* p0 = &cam[own ? tri.v[0] : tri.plane];
    const Eigen::Vector3f* p1 = &cam[own ? tri.v[1] : tri.plane + 1];
    const Eigen::Vector3f* p2 = &cam[own ? tri.v[2] : tri.plane + 2];
    LazyPlane plane{{p0, p1, p2}, &camera, {}, 0};
    for (const PixelWindow& part : parts)
      FillTriangle<kCoverage>(screen[tri.v[0]], screen[tri.v[1]], screen[tri.v[2]], &plane,
                              tri.mark, part, target);
  }
}

void Rasterizer::RenderTiles(const PinholeCamera& camera, const Rigid3d& world_from_camera,
                             const std::vector<PixelWindow>& windows, bool coverage,
                             TileScratch* scratch,
                             const std::function<void(const RasterTile&)>& consume) const {
  const std::vector<FrustumWindow> wins = FrustumWindows(camera, windows);
  if (wins.empty()) return;
  TileScratch::Impl& s = *scratch->impl;
  PixelWindow bounds = wins.front().pixels;
  for (const FrustumWindow& w : wins)
    bounds = {std::min(bounds.col0, w.pixels.col0), std::min(bounds.row0, w.pixels.row0),
              std::max(bounds.col1, w.pixels.col1), std::max(bounds.row1, w.pixels.row1)};
  const Rigid3d camera_from_world = world_from_camera.Inverse();
  const Eigen::Matrix3f R = camera_from_world.rotation.toRotationMatrix().cast<float>();
  const Eigen::Vector3f T = camera_from_world.translation.cast<float>();
  const Projector project{camera};
  s.cam.clear();
  s.screen.clear();
  s.projected.clear();
  s.triangles.clear();
  std::vector<const PixelWindow*> hit;
  for (const Chunk& chunk : chunks_) {
    WindowsReached(chunk.lo, chunk.hi, R, T, wins, &hit);
    if (hit.empty()) continue;
    const size_t base = s.cam.size(), n = chunk.vertices.size();
    s.cam.resize(base + n);
    s.screen.resize(base + n);
    s.projected.resize(base + n);
    TransformVertices(chunk.vertices, R, T, project, &s.cam[base], &s.screen[base],
                      &s.projected[base]);
    const bool with_bits = coverage && !chunk.coverage.empty();
    for (size_t t = 0; t < chunk.triangles.size(); ++t) {
      const Eigen::Vector3i v = chunk.triangles[t] + Eigen::Vector3i::Constant(int(base));
      const TriangleMark mark{chunk.ids[t] + triangle_offset, with_bits ? chunk.coverage[t] : 0};
      if (s.projected[v.x()] && s.projected[v.y()] && s.projected[v.z()]) {
        s.Add(v.x(), v.y(), v.z(), -1, mark, bounds);
      } else {
        const Eigen::Vector3f p[3] = {s.cam[v.x()], s.cam[v.y()], s.cam[v.z()]};
        if (p[0].z() >= kNearPlane || p[1].z() >= kNearPlane || p[2].z() >= kNearPlane)
          s.AddClipped(p, mark, project, bounds);
      }
    }
  }
  s.tiles_x = (camera.width + kTileSize - 1) / kTileSize;
  s.tiles_y = (camera.height + kTileSize - 1) / kTileSize;
  s.Sort();
  if (s.tile.width != kTileSize || s.tile.coverage.empty() == coverage)
    s.tile.Reset(kTileSize, kTileSize, coverage);
  std::vector<PixelWindow> parts;
  for (int ty = bounds.row0 / kTileSize; ty * kTileSize < bounds.row1; ++ty) {
    for (int tx = bounds.col0 / kTileSize; tx * kTileSize < bounds.col1; ++tx) {
      const PixelWindow rect{tx * kTileSize, ty * kTileSize,
                             std::min(camera.width, (tx + 1) * kTileSize),
                             std::min(camera.height, (ty + 1) * kTileSize)};
      parts.clear();
      for (const FrustumWindow& w : wins)
        if (const PixelWindow part = Intersection(w.pixels, rect); !Empty(part))
          parts.push_back(part);
      if (parts.empty()) continue;
      if (coverage)
        s.DrawTile<true>(rect, parts, camera);
      else
        s.DrawTile<false>(rect, parts, camera);
      for (const PixelWindow& part : parts) consume({part, &s.tile, rect.col0, rect.row0});
    }
  }
}

}  // namespace scenelabel

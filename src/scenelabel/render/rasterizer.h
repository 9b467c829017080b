// A CPU z-buffer rasterizer for triangle meshes: the nearest surface at every pixel centre, as a
// triangle id and its depth. It gives what RayCaster::Render gives (same pixel convention), about
// 30x faster on a 1920x1440 view of a 1M-triangle mesh, on one core, so callers can run one view
// per core.
//
// Coverage is exact and watertight: projected vertices are snapped to 1/16 pixel and edge
// functions are evaluated in 64-bit integers with the top-left fill rule, so a pixel centre on an
// edge shared by two triangles belongs to exactly one of them. Triangles crossing the near plane
// are clipped. Depth is interpolated perspective-correctly (1/z is linear in the image).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

#include "scenelabel/geometry/mesh.h"
#include "scenelabel/geometry/pinhole_camera.h"
#include "scenelabel/geometry/rigid3d.h"

namespace scenelabel {

// Pixel window [col0, col1) x [row0, row1).
struct PixelWindow {
  int col0 = 0, row0 = 0, col1 = 0, row1 = 0;
};

struct RasterImage {
  int width = 0, height = 0;
  std::vector<float> inv_depth;   // 1 / z (camera frame) of the nearest surface; 0 = none
  std::vector<int32_t> triangle;  // index into the mesh's triangles (or its value); -1 = none
  // Optional (empty unless asked for): the OR of the coverage bits (Rasterizer::
  // SetTriangleCoverage) of every triangle covering the pixel centre, hidden or not.
  std::vector<uint64_t> coverage;

  // Sizes the image and clears it to "nothing"; with `coverage`, sizes and clears that too.
  void Reset(int width, int height, bool coverage = false);
  // Clears only the pixels of `window` (a sized image; the rest keeps what it held).
  void Clear(const PixelWindow& window);
  size_t Index(int row, int col) const { return static_cast<size_t>(row) * width + col; }
  float Depth(size_t index) const { return inv_depth[index] > 0 ? 1.0f / inv_depth[index] : 0.0f; }
};

// A finished tile of RenderTiles: the view's pixels `pixels`, held in `image` (a tile-sized buffer
// whose pixel (0, 0) is the view's pixel (col0, row0)).
struct RasterTile {
  PixelWindow pixels;
  const RasterImage* image = nullptr;
  int col0 = 0, row0 = 0;
  size_t At(int row, int col) const { return image->Index(row - row0, col - col0); }
};

// RenderTiles' buffers for one view at a time (one per thread; reuse it from view to view).
struct TileScratch {
  TileScratch();
  ~TileScratch();
  struct Impl;
  std::unique_ptr<Impl> impl;
};

class Rasterizer {
 public:
  // Copies the mesh, grouped into spatial chunks that are culled against each view.
  explicit Rasterizer(const Mesh& mesh);

  // Draws the mesh into `out` with depth testing against what `out` already holds (so several
  // rasterizers can share one image: Reset it first). `out` must have the camera's size. Only
  // pixels inside `window` are touched when it is given. Not parallel: run views in parallel.
  void Render(const PinholeCamera& camera, const Rigid3d& world_from_camera, RasterImage* out,
              const PixelWindow* window = nullptr) const;
  // The same for several disjoint windows at once (vertices are transformed once for all).
  void Render(const PinholeCamera& camera, const Rigid3d& world_from_camera, RasterImage* out,
              const std::vector<PixelWindow>& windows) const;

  // The same pixels, ids, depths (and, with `coverage`, coverage bits) as Render into a cleared
  // image, but drawn tile by tile: the view's triangles are binned into 64 x 64 tiles, each tile
  // is drawn into a buffer that stays in cache and handed to `consume` (once per window it
  // meets), so no full-size image is ever written. Several rasterizers cannot share a view.
  void RenderTiles(const PinholeCamera& camera, const Rigid3d& world_from_camera,
                   const std::vector<PixelWindow>& windows, bool coverage, TileScratch* scratch,
                   const std::function<void(const RasterTile&)>& consume) const;

  // Added to the triangle ids written by Render (to tell several rasterizers apart).
  int32_t triangle_offset = 0;

  // Makes Render write values[t] instead of the triangle index t (e.g. an owner per triangle, so
  // that callers need no per-pixel lookup). Values must be >= -1; -1 then reads as "none".
  void SetTriangleValues(const std::vector<int32_t>& values);

  // Gives each triangle (by its index in the mesh) bits that Render ORs into the coverage of
  // every pixel centre it covers, in front or hidden, when the image has coverage: e.g. one bit
  // per box, so one pass gives each box's whole (amodal) mask next to the visible one.
  void SetTriangleCoverage(const std::vector<uint64_t>& bits);

  size_t num_triangles() const { return num_triangles_; }

  static constexpr float kNearPlane = 0.01f;  // metres

 private:
  struct Chunk {
    Eigen::Vector3f lo, hi;                  // bounds of its vertices
    std::vector<Eigen::Vector3f> vertices;   // local copies
    std::vector<Eigen::Vector3i> triangles;  // into `vertices`
    std::vector<int32_t> source;             // triangle index in the input mesh
    std::vector<int32_t> ids;                // what is written: `source` or its value
    std::vector<uint64_t> coverage;          // per triangle; empty = none set
  };
  std::vector<Chunk> chunks_;
  size_t num_triangles_ = 0;
};

}  // namespace scenelabel

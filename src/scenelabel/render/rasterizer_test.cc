#include "scenelabel/render/rasterizer.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>

#include "scenelabel/render/ray_caster.h"

namespace scenelabel {
namespace {

PinholeCamera Camera(int w, int h, double f) {
  PinholeCamera c;
  c.width = w;
  c.height = h;
  c.fx = c.fy = f;
  c.cx = 0.5 * (w - 1) + 0.37;
  c.cy = 0.5 * (h - 1) - 0.21;
  return c;
}

// A grid of n x n quads on the plane z = z0 spanning [-half, half]^2, jittered in z.
Mesh Grid(int n, float half, float z0, float jitter, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(-jitter, jitter);
  Mesh m;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i)
      m.vertices.emplace_back(-half + 2 * half * i / n, -half + 2 * half * j / n, z0 + u(rng));
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) {
      const int a = j * (n + 1) + i;
      m.triangles.emplace_back(a, a + 1, a + n + 2);
      m.triangles.emplace_back(a, a + n + 2, a + n + 1);
    }
  }
  return m;
}

// Jittered grid patches of random size, tilt and place about 2 m in front of the camera.
struct Patches {
  int count, cells;
  float size;                // half size, from `size` to twice it
  float y_spread, z_spread;  // metres around (0, 0, 2); x spreads by 1 m
  uint64_t seed;             // of the first patch's jitter
};
void AddPatches(const Patches& p, std::mt19937_64& rng, Mesh* scene) {
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  for (int k = 0; k < p.count; ++k) {
    Mesh g = Grid(p.cells, p.size + p.size * std::abs(u(rng)), 0.0f, 0.03f, p.seed + k);
    const Eigen::Quaternionf q(
        Eigen::AngleAxisf(3 * u(rng), Eigen::Vector3f(u(rng), u(rng), 1).normalized()));
    const float x = u(rng), y = p.y_spread * u(rng);
    const Eigen::Vector3f t(x, y, 2.0f + p.z_spread * u(rng));
    for (auto& v : g.vertices) v = q * v + t;
    scene->Append(g);
  }
}

TEST(Rasterizer, SharedEdgesLeaveNoHolesAndNoOverlap) {
  // A fine grid that covers the whole view: every pixel centre is covered exactly once, even
  // those on the grid's diagonals and shared edges.
  const Mesh grid = Grid(40, 3.0f, 2.0f, 0.0f, 1);
  Rasterizer raster(grid);
  PinholeCamera camera = Camera(64, 48, 40);
  camera.cx = 31.5;  // pixel centres land exactly on grid lines
  camera.cy = 23.5;
  RasterImage image;
  image.Reset(64, 48);
  raster.Render(camera, Rigid3d(), &image);
  for (size_t i = 0; i < image.triangle.size(); ++i) {
    ASSERT_GE(image.triangle[i], 0) << i;
    EXPECT_NEAR(image.Depth(i), 2.0f, 1e-5);
  }
}

TEST(Rasterizer, AgreesWithRayCasting) {
  // Random boxes-and-plane scene seen from random poses; compare with Embree ray casting.
  Mesh scene = Grid(30, 2.0f, 3.0f, 0.05f, 2);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  AddPatches({20, 6, 0.1f, 1.0f, 0.8f, 10}, rng, &scene);
  Rasterizer raster(scene);
  RayCaster caster;
  caster.AddMesh(scene);
  caster.Commit();
  const PinholeCamera camera = Camera(160, 120, 110);
  for (int view = 0; view < 4; ++view) {
    const Rigid3d pose(Eigen::Quaterniond(Eigen::AngleAxisd(
                           0.2 * u(rng), Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized())),
                       Eigen::Vector3d(0.3 * u(rng), 0.3 * u(rng), 0.3 * u(rng)));
    RasterImage image;
    image.Reset(camera.width, camera.height);
    raster.Render(camera, pose, &image);
    HitImage hits;
    caster.Render(camera, pose, &hits);
    int same = 0, total = 0;
    for (size_t i = 0; i < image.triangle.size(); ++i) {
      ++total;
      if (hits.triangle[i] == image.triangle[i]) {
        ++same;
        if (image.triangle[i] >= 0) {
          EXPECT_NEAR(image.Depth(i), hits.depth[i], 1e-5 * hits.depth[i]);
        }
      } else if (image.triangle[i] >= 0 && hits.triangle[i] >= 0 &&
                 std::abs(image.Depth(i) - hits.depth[i]) < 1e-3f * hits.depth[i]) {
        ++same;  // a pixel centre on an edge between two triangles of one surface
      }
    }
    // Pixel centres within 1/32 pixel of a silhouette edge may differ (vertices are snapped).
    EXPECT_GT(same, total * 0.998) << "view " << view;
  }
}

TEST(Rasterizer, ClipsAtTheNearPlaneAndSharesADepthBuffer) {
  // A floor passing under and behind the camera: the part in front is drawn, nothing behind.
  Mesh floor;
  floor.vertices = {{-500, 1, -500}, {500, 1, -500}, {500, 1, 500}, {-500, 1, 500}};
  floor.triangles = {{0, 1, 2}, {0, 2, 3}};
  Mesh wall;
  wall.vertices = {{-1, -1, 4}, {1, -1, 4}, {1, 2, 4}, {-1, 2, 4}};
  wall.triangles = {{0, 1, 2}, {0, 2, 3}};
  Rasterizer a(floor), b(wall);
  b.triangle_offset = 100;
  const PinholeCamera camera = Camera(64, 48, 40);
  RasterImage image;
  image.Reset(64, 48);
  a.Render(camera, Rigid3d(), &image);
  b.Render(camera, Rigid3d(), &image);
  for (int row = 0; row < 48; ++row) {
    for (int col = 0; col < 64; ++col) {
      const size_t i = image.Index(row, col);
      const double ray_y = (row - camera.cy) / camera.fy, ray_x = (col - camera.cx) / camera.fx;
      const double floor_z = ray_y > 0.002 ? 1.0 / ray_y : 1e9;
      const bool on_wall = std::abs(ray_x * 4) < 1 && ray_y * 4 > -1 && ray_y * 4 < 2;
      const double expected = on_wall ? std::min(4.0, floor_z) : floor_z;
      if (expected > 1e8) {
        EXPECT_EQ(image.triangle[i], -1) << row << "," << col;
        continue;
      }
      ASSERT_GE(image.triangle[i], 0) << row << "," << col;
      EXPECT_EQ(image.triangle[i] >= 100, on_wall && 4.0 < floor_z) << row << "," << col;
      EXPECT_NEAR(image.Depth(i), expected, 1e-4 * expected) << row << "," << col;
    }
  }
}

TEST(Rasterizer, WindowLimitsThePixelsTouched) {
  const Mesh grid = Grid(4, 3.0f, 2.0f, 0.0f, 1);
  Rasterizer raster(grid);
  const PinholeCamera camera = Camera(32, 24, 20);
  RasterImage image;
  image.Reset(32, 24);
  const PixelWindow window{5, 6, 12, 9};
  raster.Render(camera, Rigid3d(), &image, &window);
  for (int row = 0; row < 24; ++row)
    for (int col = 0; col < 32; ++col)
      EXPECT_EQ(image.triangle[image.Index(row, col)] >= 0,
                col >= 5 && col < 12 && row >= 6 && row < 9);
}

TEST(Rasterizer, TilesGiveWhatTheWholeImageGives) {
  // Boxes of grids over a floor that passes under and behind the camera (near-plane clipping),
  // a view that is not a whole number of tiles, two windows: every pixel of the windows has the
  // same id, depth and coverage bits tile by tile as in the whole image, once.
  Mesh scene;
  scene.vertices = {{-50, 1, -50}, {50, 1, -50}, {50, 1, 50}, {-50, 1, 50}};
  scene.triangles = {{0, 1, 2}, {0, 2, 3}};
  std::mt19937_64 rng(5);
  AddPatches({12, 8, 0.2f, 0.5f, 1.0f, 20}, rng, &scene);
  std::vector<uint64_t> bits(scene.triangles.size());
  for (size_t t = 0; t < bits.size(); ++t) bits[t] = uint64_t{1} << (t % 7);
  Rasterizer raster(scene);
  raster.SetTriangleCoverage(bits);
  raster.triangle_offset = 3;
  const PinholeCamera camera = Camera(150, 100, 90);
  const std::vector<PixelWindow> windows = {{0, 0, 70, 100}, {80, 10, 150, 77}};
  const Rigid3d pose(Eigen::Quaterniond(Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitX())),
                     Eigen::Vector3d(0.1, -0.2, 0.0));
  RasterImage whole;
  whole.Reset(camera.width, camera.height, true);
  raster.Render(camera, pose, &whole, windows);
  std::vector<int> seen(whole.triangle.size(), 0);
  TileScratch scratch;
  int drawn = 0;
  raster.RenderTiles(camera, pose, windows, true, &scratch, [&](const RasterTile& tile) {
    for (int row = tile.pixels.row0; row < tile.pixels.row1; ++row) {
      for (int col = tile.pixels.col0; col < tile.pixels.col1; ++col) {
        const size_t i = whole.Index(row, col), j = tile.At(row, col);
        ++seen[i];
        ASSERT_EQ(tile.image->triangle[j], whole.triangle[i]) << row << "," << col;
        ASSERT_EQ(tile.image->inv_depth[j], whole.inv_depth[i]) << row << "," << col;
        ASSERT_EQ(tile.image->coverage[j], whole.coverage[i]) << row << "," << col;
        drawn += whole.triangle[i] >= 0;
      }
    }
  });
  for (int row = 0; row < camera.height; ++row)
    for (int col = 0; col < camera.width; ++col) {
      const bool in_window = (col < 70) || (col >= 80 && row >= 10 && row < 77);
      EXPECT_EQ(seen[whole.Index(row, col)], in_window ? 1 : 0) << row << "," << col;
    }
  EXPECT_GT(drawn, 6000);  // the floor and the boxes fill most of the windows (11690 pixels)
}

}  // namespace
}  // namespace scenelabel

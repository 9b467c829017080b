#include "scenelabel/render/ray_caster.h"

#include <gtest/gtest.h>

#include <cmath>

namespace scenelabel {
namespace {

// A square [-1,1]^2 at z = z0 facing the camera.
Mesh Square(float z0, float half = 1.0f) {
  Mesh m;
  m.vertices = {{-half, -half, z0}, {half, -half, z0}, {half, half, z0}, {-half, half, z0}};
  m.triangles = {{0, 1, 2}, {0, 2, 3}};
  return m;
}

TEST(RayCaster, HitsNearestSurface) {
  RayCaster caster;
  EXPECT_EQ(caster.AddMesh(Square(3.0f)), 0);
  EXPECT_EQ(caster.AddMesh(Square(2.0f, 0.5f)), 1);
  caster.Commit();
  RayHit hit = caster.Intersect({0, 0, 0}, {0, 0, 1});
  ASSERT_TRUE(hit.Valid());
  EXPECT_EQ(hit.mesh, 1);
  EXPECT_FLOAT_EQ(hit.t, 2.0f);
  hit = caster.Intersect({0.8f, 0, 0}, {0, 0, 1});
  ASSERT_TRUE(hit.Valid());
  EXPECT_EQ(hit.mesh, 0);
  EXPECT_FLOAT_EQ(hit.t, 3.0f);
  EXPECT_FALSE(caster.Intersect({0, 0, 0}, {0, 0, -1}).Valid());
  EXPECT_FALSE(caster.Intersect({5, 0, 0}, {0, 0, 1}).Valid());
}

TEST(RayCaster, DistanceFindsTheNearestFaceEdgeOrCorner) {
  RayCaster caster;
  caster.AddMesh(Square(3.0f));
  caster.AddMesh(Square(2.0f, 0.5f));
  caster.Commit();
  EXPECT_NEAR(caster.Distance({0, 0, 0}), 2.0f, 1e-6);           // face of the nearer square
  EXPECT_NEAR(caster.Distance({0.2f, 0.1f, 2.5f}), 0.5f, 1e-6);  // between the two: either face
  EXPECT_NEAR(caster.Distance({0.8f, 0, 2.0f}), 0.3f, 1e-6);     // beyond the small one's edge
  EXPECT_NEAR(caster.Distance({2.0f, 2.0f, 3.0f}), std::sqrt(2.0f), 1e-6);   // corner of the big
  EXPECT_NEAR(caster.Distance({0.8f, 0.8f, 2.0f}), std::sqrt(0.18f), 1e-5);  // small one's corner
  EXPECT_TRUE(std::isinf(caster.Distance({0, 0, 0}, 1.0f)));  // nothing within the radius
  EXPECT_NEAR(caster.Distance({0, 0, 0}, 2.5f), 2.0f, 1e-6);
}

TEST(RayCaster, RenderGivesDepthAlongZAtPixelCentres) {
  RayCaster caster;
  caster.AddMesh(Square(2.0f, 0.5f));
  caster.Commit();
  PinholeCamera camera;
  camera.width = 9;
  camera.height = 9;
  camera.fx = camera.fy = 8.0;
  camera.cx = camera.cy = 4.0;
  HitImage image;
  caster.Render(camera, Rigid3d(), &image);
  // The square spans x in [-0.5, 0.5] at z = 2: u = 8 * x / 2 + 4 in [2, 6].
  for (int row = 0; row < 9; ++row) {
    for (int col = 0; col < 9; ++col) {
      const bool inside = col >= 2 && col <= 6 && row >= 2 && row <= 6;
      const size_t i = image.Index(row, col);
      if (col == 2 || col == 6 || row == 2 || row == 6) continue;  // exactly on the edge
      EXPECT_EQ(image.mesh[i] == 0, inside) << row << "," << col;
      if (inside) {
        EXPECT_NEAR(image.depth[i], 2.0f, 1e-5);
      } else {
        EXPECT_EQ(image.depth[i], 0.0f);
      }
    }
  }
}

}  // namespace
}  // namespace scenelabel

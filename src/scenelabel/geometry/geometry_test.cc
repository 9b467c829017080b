#include <gtest/gtest.h>

#include <random>

#include "scenelabel/geometry/mesh.h"
#include "scenelabel/geometry/oriented_box.h"
#include "scenelabel/geometry/pinhole_camera.h"
#include "scenelabel/geometry/point_grid.h"
#include "scenelabel/geometry/rigid3d.h"

namespace scenelabel {
namespace {

Rigid3d RandomPose(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Quaterniond q(n(rng), n(rng), n(rng), n(rng));
  return Rigid3d(q.normalized(), Eigen::Vector3d(n(rng), n(rng), n(rng)));
}

TEST(Rigid3d, InverseComposesToIdentity) {
  std::mt19937 rng(1);
  for (int i = 0; i < 100; ++i) {
    const Rigid3d a = RandomPose(rng);
    const Eigen::Vector3d p(0.3 * i, -1.0, 2.0);
    EXPECT_LT(((a.Inverse() * a) * p - p).norm(), 1e-12);
    EXPECT_LT((Rigid3d::FromMatrix(a.ToMatrix()) * p - a * p).norm(), 1e-12);
    const Rigid3d b = RandomPose(rng);
    EXPECT_LT(((a * b) * p - a * (b * p)).norm(), 1e-12);
  }
}

TEST(PinholeCamera, ProjectUnprojectRoundTrip) {
  PinholeCamera c{640, 480, 500.0, 505.0, 319.5, 239.5};
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> u(0, 640), z(0.1, 10);
  for (int i = 0; i < 100; ++i) {
    const Eigen::Vector2d px(u(rng), u(rng) * 0.75);
    const double depth = z(rng);
    EXPECT_LT((c.Project(c.Unproject(px, depth)) - px).norm(), 1e-9);
  }
  // The principal point is the pixel the optical axis hits.
  EXPECT_LT((c.Project({0, 0, 1}) - Eigen::Vector2d(319.5, 239.5)).norm(), 1e-12);
}

TEST(PinholeCamera, ScalingKeepsPixelCentresConsistent) {
  // A 4x4 image whose centre is at (1.5, 1.5), scaled to 2x2: the centre is at (0.5, 0.5).
  PinholeCamera c{4, 4, 4.0, 4.0, 1.5, 1.5};
  const PinholeCamera s = c.Scaled(2, 2);
  EXPECT_DOUBLE_EQ(s.cx, 0.5);
  EXPECT_DOUBLE_EQ(s.fx, 2.0);
  // A ray through the left edge of the big image (u = -0.5) goes through the small one's too.
  const Eigen::Vector3d ray = c.Unproject({-0.5, 1.5}, 1.0);
  EXPECT_NEAR(s.Project(ray).x(), -0.5, 1e-12);
}

TEST(OrientedBox, CornersAndContains) {
  OrientedBox box;
  box.center = {1, 2, 3};
  box.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()));
  box.dimensions = {2, 4, 6};
  const auto corners = box.Corners();
  // Corner 0 is (-1,-2,-3) in the box; rotated 90° about z: (2,-1,-3).
  EXPECT_LT((corners[0] - Eigen::Vector3d(1 + 2, 2 - 1, 0)).norm(), 1e-12);
  EXPECT_LT((corners[7] - Eigen::Vector3d(1 - 2, 2 + 1, 6)).norm(), 1e-12);
  EXPECT_TRUE(box.Contains({1, 2, 3}));
  EXPECT_TRUE(box.Contains({2.9, 2.9, 5.9}));  // x extent is 4 after rotation
  EXPECT_FALSE(box.Contains({1, 3.5, 3}));     // y extent is only 2
  EXPECT_DOUBLE_EQ(box.Volume(), 48.0);
}

TEST(Mesh, AppendOffsetsIndicesAndNormalsPointOut) {
  Mesh a;
  a.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  a.triangles = {{0, 1, 2}};
  Mesh b = a;
  a.Append(b);
  ASSERT_EQ(a.triangles.size(), 2u);
  EXPECT_EQ(a.triangles[1], Eigen::Vector3i(3, 4, 5));
  a.ComputeVertexNormals();
  EXPECT_LT((a.normals[4] - Eigen::Vector3f(0, 0, 1)).norm(), 1e-6);
}

TEST(PointGrid, NearVisitsEveryPointWithinOneCellAcrossNegativeCoordinates) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-0.5f, 0.5f);
  std::vector<Eigen::Vector3f> points(2000);
  PointGrid grid(0.05);
  for (size_t i = 0; i < points.size(); ++i) {
    points[i] = Eigen::Vector3f(u(rng), u(rng), u(rng));
    grid.Add(points[i], static_cast<int>(i));
  }
  for (int q = 0; q < 50; ++q) {
    const Eigen::Vector3f p(u(rng), u(rng), u(rng));
    std::vector<char> visited(points.size(), 0);
    grid.ForEachNear(p, [&](int i) { visited[i] = 1; });
    for (size_t i = 0; i < points.size(); ++i) {
      if ((points[i] - p).norm() <= 0.05f) EXPECT_TRUE(visited[i]) << i;
      if ((points[i] - p).cwiseAbs().maxCoeff() > 0.1f) EXPECT_FALSE(visited[i]) << i;
    }
  }
  size_t all = 0;
  grid.ForEach([&](int) { ++all; });
  EXPECT_EQ(all, points.size());
}

}  // namespace
}  // namespace scenelabel

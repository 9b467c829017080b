#include <gtest/gtest.h>

#include <functional>
#include <numeric>

#include "scenelabel/segment/ownership.h"
#include "scenelabel/segment/support_surfaces.h"
#include "scenelabel/segment/surface_graph.h"
#include "scenelabel/util/error.h"
#include "testing/meshes.h"

namespace scenelabel {
namespace {

using testing::HeightField;

struct Block {
  float x0, x1, z0, z1, height;
  bool Holds(float x, float z) const { return x >= x0 && x <= x1 && z >= z0 && z <= z1; }
};

// Two blocks touching along x = 0 on a floor: A 30 cm tall, B 20 cm, different colours.
const Block kA{-0.30f, 0.0f, -0.15f, 0.15f, 0.30f};
const Block kB{0.0f, 0.25f, -0.12f, 0.12f, 0.20f};

Mesh TwoTouchingBlocks() {
  auto height = [](float x, float z) {
    if (kA.Holds(x, z)) return kA.height;
    if (kB.Holds(x, z)) return kB.height;
    return 0.0f;
  };
  auto colour = [](float x, float z) {
    if (kA.Holds(x, z)) return Eigen::Vector3f(0.8f, 0.2f, 0.2f);
    if (kB.Holds(x, z)) return Eigen::Vector3f(0.2f, 0.3f, 0.8f);
    return Eigen::Vector3f(0.5f, 0.5f, 0.45f);
  };
  return HeightField(height, colour, -1.0f, 1.0f, -1.0f, 1.0f, 0.01f);
}

OrientedBox AxisBox(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  OrientedBox b;
  b.center = (lo + hi) / 2;
  b.dimensions = hi - lo;
  return b;
}

std::vector<OrientedBox> Reach(const std::vector<OrientedBox>& boxes) {
  std::vector<OrientedBox> reach;
  for (const OrientedBox& b : boxes) reach.push_back(BoxReach(b, OwnershipOptions()));
  return reach;
}

// Which block a triangle of the height field lies on: 0 = A, 1 = B, -1 = floor. Its highest
// vertex decides: a wall's triangles join the block above them.
int TrueOwner(const Mesh& mesh, int t) {
  float top = 0;
  for (int c = 0; c < 3; ++c) top = std::max(top, mesh.vertices[mesh.triangles[t][c]].y());
  if (top < 0.001f) return -1;
  return top > 0.25f ? 0 : 1;
}

TEST(SurfaceGraph, NeighboursShareAnEdge) {
  const Mesh mesh = TwoTouchingBlocks();
  const SurfaceGraph g = BuildSurfaceGraph(mesh);
  ASSERT_EQ(g.size(), static_cast<int>(mesh.triangles.size()));
  // Inner triangles of a grid have three neighbours, border ones fewer.
  int three = 0;
  for (int t = 0; t < g.size(); ++t) {
    const long n = g.end(t) - g.begin(t);
    EXPECT_LE(n, 3);
    three += n == 3;
    for (const int32_t* m = g.begin(t); m != g.end(t); ++m) {
      EXPECT_NE(*m, t);
      EXPECT_NE(std::find(g.begin(*m), g.end(*m), t), g.end(*m));  // symmetric
    }
  }
  EXPECT_GT(three, g.size() * 9 / 10);
  EXPECT_NEAR(std::accumulate(g.area.begin(), g.area.end(), 0.0),
              4.0 + 2 * 0.3 * 0.6 + 2 * 0.3 * 0.3 + 0.1 * 0.24 + 2 * 0.2 * 0.25, 0.3);
}

TEST(SurfaceGraph, FoldsIntoTheFloorAreConcave) {
  // Floor, then up a wall: a valley; top of a block, then down its wall: a ridge.
  const Mesh mesh = HeightField([](float x, float) { return x > 0.0f ? 0.2f : 0.0f; },
                                [](float, float) { return Eigen::Vector3f::Constant(0.5f); }, -0.1f,
                                0.1f, -0.05f, 0.05f, 0.01f);
  const SurfaceGraph g = BuildSurfaceGraph(mesh);
  int valleys = 0, ridges = 0;
  for (int t = 0; t < g.size(); ++t) {
    for (const int32_t* n = g.begin(t); n != g.end(t); ++n) {
      if (g.normal[t].dot(g.normal[*n]) > 0.95f) continue;
      const float y = std::min(g.centroid[t].y(), g.centroid[*n].y());
      if (y < 0.05f) valleys += IsConcave(g, t, *n) ? 1 : -100;
      if (y > 0.15f) ridges += IsConcave(g, t, *n) ? -100 : 1;
    }
  }
  EXPECT_GT(valleys, 0);
  EXPECT_GT(ridges, 0);
}

TEST(SupportSurfaces, TheFloorIsSupportTheBlocksAreNot) {
  const Mesh mesh = TwoTouchingBlocks();
  const SurfaceGraph g = BuildSurfaceGraph(mesh);
  const std::vector<OrientedBox> boxes = {AxisBox({-0.32, -0.01, -0.17}, {0.05, 0.33, 0.17}),
                                          AxisBox({-0.04, -0.01, -0.14}, {0.27, 0.22, 0.14})};
  const SupportSurfaces support = FindSupportSurfaces(g, Reach(boxes));
  ASSERT_GE(support.planes.size(), 1u);
  EXPECT_NEAR(std::abs(support.planes[0].normal.y()), 1.0, 1e-3);
  EXPECT_NEAR(support.areas[0], 4.0 - 0.3 * 0.3 - 0.25 * 0.24, 0.1);
  int floor_missed = 0, block_taken = 0;
  for (int t = 0; t < g.size(); ++t) {
    if (TrueOwner(mesh, t) < 0) {
      floor_missed += support.surface[t] < 0;
    } else {
      block_taken += support.surface[t] >= 0;
    }
  }
  EXPECT_LT(floor_missed, 200);  // the floor's triangles at the foot of the walls
  EXPECT_EQ(block_taken, 0);
}

TEST(SupportSurfaces, AFlatObjectInsideItsBoxStaysTheObjects) {
  // One large block top (0.6 x 0.6 m) wholly inside its box: a plane, but not support.
  const Block big{-0.3f, 0.3f, -0.3f, 0.3f, 0.4f};
  const Mesh mesh = HeightField([&](float x, float z) { return big.Holds(x, z) ? 0.4f : 0.0f; },
                                [](float, float) { return Eigen::Vector3f::Constant(0.5f); }, -1.0f,
                                1.0f, -1.0f, 1.0f, 0.01f);
  const SurfaceGraph g = BuildSurfaceGraph(mesh);
  const SupportSurfaces support =
      FindSupportSurfaces(g, Reach({AxisBox({-0.33, -0.01, -0.33}, {0.33, 0.43, 0.33})}));
  for (int t = 0; t < g.size(); ++t) {
    if (g.centroid[t].y() > 0.39f) ASSERT_EQ(support.surface[t], -1) << t;
  }
}

// Fraction of the blocks' triangles (by area) whose owner is the true one, and of the floor's
// that stay background.
struct OwnerScore {
  double blocks = 0, floor = 0;
};
OwnerScore Score(const Mesh& mesh, const SurfaceGraph& g, const std::vector<int32_t>& owner) {
  double right[2] = {0, 0}, total[2] = {0, 0};
  for (int t = 0; t < g.size(); ++t) {
    const int truth = TrueOwner(mesh, t);
    const int i = truth < 0 ? 1 : 0;
    total[i] += g.area[t];
    right[i] += owner[t] == truth ? g.area[t] : 0.0;
  }
  return {right[0] / total[0], right[1] / total[1]};
}

TEST(OwnSurfaces, OverlappingBoxesSplitTouchingObjectsWhereTheyMeet) {
  const Mesh mesh = TwoTouchingBlocks();
  const SurfaceGraph g = BuildSurfaceGraph(mesh);
  // Loose boxes: each reaches 5 cm over its neighbour, both 1 cm into the floor.
  const std::vector<OrientedBox> boxes = {AxisBox({-0.32, -0.01, -0.17}, {0.05, 0.33, 0.17}),
                                          AxisBox({-0.05, -0.01, -0.14}, {0.27, 0.22, 0.14})};
  const SupportSurfaces support = FindSupportSurfaces(g, Reach(boxes));
  const std::vector<int32_t> owner = OwnSurfaces(g, support.surface, boxes);
  const OwnerScore score = Score(mesh, g, owner);
  EXPECT_GT(score.blocks, 0.97);
  EXPECT_GT(score.floor, 0.98);
}

TEST(OwnSurfaces, ABoxDrawnTooLowStillGetsTheObjectsTop) {
  const Mesh mesh = TwoTouchingBlocks();
  const SurfaceGraph g = BuildSurfaceGraph(mesh);
  // A's box ends 3 cm below A's top (10 % short), B's 2 cm short of B's far side.
  const std::vector<OrientedBox> boxes = {AxisBox({-0.31, -0.01, -0.16}, {0.0, 0.27, 0.16}),
                                          AxisBox({0.0, 0.01, -0.13}, {0.23, 0.21, 0.13})};
  const SupportSurfaces support = FindSupportSurfaces(g, Reach(boxes));
  const std::vector<int32_t> owner = OwnSurfaces(g, support.surface, boxes);
  double top = 0, top_owned = 0;
  for (int t = 0; t < g.size(); ++t) {
    if (g.centroid[t].y() < 0.295f || !kA.Holds(g.centroid[t].x(), g.centroid[t].z())) continue;
    top += g.area[t];
    top_owned += owner[t] == 0 ? g.area[t] : 0.0;
  }
  EXPECT_GT(top_owned / top, 0.99);
  EXPECT_GT(Score(mesh, g, owner).blocks, 0.95);
}

TEST(OwnSurfaces, AnObjectInsideAnothersBoxGoesToTheSmallerBox) {
  const Mesh mesh = TwoTouchingBlocks();
  const SurfaceGraph g = BuildSurfaceGraph(mesh);
  // B's box lies wholly inside a big box drawn around both blocks.
  const std::vector<OrientedBox> boxes = {AxisBox({-0.32, -0.01, -0.17}, {0.27, 0.33, 0.17}),
                                          AxisBox({-0.01, -0.01, -0.13}, {0.26, 0.21, 0.13})};
  const SupportSurfaces support = FindSupportSurfaces(g, Reach(boxes));
  const std::vector<int32_t> owner = OwnSurfaces(g, support.surface, boxes);
  EXPECT_GT(Score(mesh, g, owner).blocks, 0.95);
}

TEST(OwnershipOptions, BadFieldsAreNamed) {
  OwnershipOptions o;
  o.reach_max_m = 0.001;
  try {
    o.Validate();
    FAIL();
  } catch (const OptionError& e) {
    EXPECT_NE(std::string(e.what()).find("reach_max_m"), std::string::npos);
  }
  SupportSurfaceOptions s;
  s.loose_inlier_m = 0.001;
  EXPECT_THROW(s.Validate(), OptionError);
}

}  // namespace
}  // namespace scenelabel

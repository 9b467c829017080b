#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <numeric>

#include "scenelabel/segment/ownership.h"
#include "scenelabel/segment/proposals.h"
#include "scenelabel/segment/scene_segments.h"
#include "scenelabel/segment/scene_up.h"
#include "scenelabel/segment/segment_fit.h"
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

// A block (38 x 15 cm, 10 cm tall, brown) with a shoe-sized one (24 x 9 cm, 10 cm more, red)
// standing on it; the upper block's walls rise from the lower one's top in a 3 cm fillet, as the
// fused mesh rounds the valley where they meet.
const Block kLower{-0.19f, 0.19f, -0.075f, 0.075f, 0.10f};
const Block kUpper{-0.12f, 0.12f, -0.045f, 0.045f, 0.20f};

float StackedHeight(float x, float z) {
  if (!kLower.Holds(x, z)) return 0.0f;
  if (!kUpper.Holds(x, z)) return kLower.height;
  const float inside = std::min({x - kUpper.x0, kUpper.x1 - x, z - kUpper.z0, kUpper.z1 - z});
  const float u = std::min(1.0f, inside / 0.03f);
  return kLower.height + (kUpper.height - kLower.height) * u * u;
}

// The same, as a 1 cm fused mesh rounds it where the lower top around the upper block is narrow
// (1.5 cm on the long sides): the lower top's edge rounded over 1 cm, the valley at the upper
// block's foot widened by 1 cm onto the lower top, so the strip between them has no flat part.
const Block kNarrowLower{-0.19f, 0.19f, -0.06f, 0.06f, 0.10f};

float Distance(const Block& b, float x, float z) {  // from outside the block to its outline
  const float dx = std::max({b.x0 - x, x - b.x1, 0.0f}), dz = std::max({b.z0 - z, z - b.z1, 0.0f});
  return std::sqrt(dx * dx + dz * dz);
}

float RoundedStackedHeight(float x, float z) {
  if (!kNarrowLower.Holds(x, z)) return 0.0f;
  if (kUpper.Holds(x, z)) return StackedHeight(x, z);
  const float r = 0.01f;
  const float edge = std::min(
      {x - kNarrowLower.x0, kNarrowLower.x1 - x, z - kNarrowLower.z0, kNarrowLower.z1 - z});
  float h = kNarrowLower.height;
  if (edge < r) h -= r - std::sqrt(r * r - (r - edge) * (r - edge));
  const float out = Distance(kUpper, x, z);
  if (out < r) h += 0.02f * (1 - out / r) * (1 - out / r);
  return h;
}

Mesh StackedBlocks(float (*height)(float, float) = StackedHeight) {
  return HeightField(
      height,
      [](float x, float z) {
        return kUpper.Holds(x, z) ? Eigen::Vector3f(0.7f, 0.1f, 0.1f)
                                  : Eigen::Vector3f(0.45f, 0.3f, 0.15f);
      },
      -0.6f, 0.6f, -0.6f, 0.6f, 0.005f);
}

// Shares (by area) of the stacked blocks' surfaces that their own boxes own (box 0 the lower
// block's, box 1 the upper's): the lower block's visible top, its walls, the upper block above its
// fillet.
struct StackedShares {
  double lower_top = 0, lower_walls = 0, upper = 0;
};

StackedShares StackedOwnership(const std::vector<OrientedBox>& boxes,
                               const OwnershipOptions& options,
                               float (*height)(float, float) = StackedHeight) {
  const Mesh mesh = StackedBlocks(height);
  const SurfaceGraph g = BuildSurfaceGraph(mesh);
  const SupportSurfaces support = FindSupportSurfaces(g, Reach(boxes));
  const std::vector<int32_t> owner = OwnSurfaces(g, support.surface, boxes, options);
  std::array<double, 3> area{}, owned{};
  for (int t = 0; t < g.size(); ++t) {
    const Eigen::Vector3f& c = g.centroid[t];
    int part = -1;
    if (c.y() > kLower.height - 0.012f && c.y() < kLower.height + 0.002f &&
        !kUpper.Holds(c.x(), c.z()))
      part = 0;
    if (c.y() > 0.005f && c.y() < kLower.height - 0.012f) part = 1;
    if (c.y() > kLower.height + 0.02f && kUpper.Holds(c.x(), c.z())) part = 2;
    if (part < 0) continue;
    area[part] += g.area[t];
    owned[part] += owner[t] == (part == 2 ? 1 : 0) ? g.area[t] : 0.0;
  }
  return {owned[0] / area[0], owned[1] / area[1], owned[2] / area[2]};
}

// Boxes as drawn: the lower one ends 4 mm below its top, the upper one starts 4 mm above it and
// is 1 cm short of the upper block's length.
double LowerTopOwned(const OwnershipOptions& options) {
  return StackedOwnership({AxisBox({-0.195, -0.01, -0.08}, {0.195, 0.096, 0.08}),
                           AxisBox({-0.115, 0.104, -0.046}, {0.115, 0.21, 0.046})},
                          options)
      .lower_top;
}

TEST(OwnSurfaces, WhatAnObjectStandsOnStaysTheObjectBeneaths) {
  EXPECT_GT(LowerTopOwned(OwnershipOptions()), 0.97);
  // Without the rule the upper box takes much of the top around it.
  OwnershipOptions off;
  off.base_outside_fraction = 0;
  EXPECT_LT(LowerTopOwned(off), 0.9);
}

// Boxes as loose as dev seed 1010's: the lower block's box reaches 9 cm over its top (so the upper
// block lies wholly in its reach, and the upper box is nested), the upper box starts 8 mm below
// the lower top and reaches 2 cm beyond the upper block's sides, to 1 cm of the lower top's edge.
TEST(OwnSurfaces, ALooseBoxOnAnotherObjectKeepsOffItsTopAndSides) {
  const std::vector<OrientedBox> boxes = {AxisBox({-0.195, -0.01, -0.065}, {0.195, 0.19, 0.065}),
                                          AxisBox({-0.13, 0.092, -0.055}, {0.13, 0.21, 0.055})};
  auto shares = [&](double clear_m, double below_m) {
    OwnershipOptions o;
    o.base_clear_m = clear_m;
    o.base_below_m = below_m;
    return StackedOwnership(boxes, o, RoundedStackedHeight);
  };
  const OwnershipOptions defaults;
  const StackedShares on = shares(defaults.base_clear_m, defaults.base_below_m);
  EXPECT_GT(on.lower_top, 0.9);
  EXPECT_GT(on.lower_walls, 0.99);
  EXPECT_GT(on.upper, 0.97);
  // Without the two rules the upper box seeds the lower top's strip inside it and floods over its
  // rounded edge; each rule alone wins much of it back.
  const double none = shares(0, 0.2).lower_top;
  EXPECT_LT(none, 0.8);
  EXPECT_GT(shares(defaults.base_clear_m, 0.2).lower_top, none + 0.1);
  EXPECT_GT(shares(0, defaults.base_below_m).lower_top, none + 0.1);
}

// A block (30 cm, 20 cm tall, red) and, 3 cm from its corner, an unannotated round container
// (30 cm across, 15 cm tall, its wall 1.5 cm thick, tan). The block's loose box reaches 5 cm
// towards the container, over a piece of its wall.
const Block kClipped{-0.30f, 0.0f, -0.15f, 0.15f, 0.20f};
const Eigen::Vector2f kContainerCentre(0.15f, 0.25f);

float ContainerWall(float x, float z) {
  const float r = (Eigen::Vector2f(x, z) - kContainerCentre).norm();
  return r <= 0.15f && r >= 0.135f ? 0.15f : 0.0f;
}

// The shares (by area) of the block's surface its box owns, and of the container's walls it owns.
std::pair<double, double> ClippedContainerOwned(const OwnershipOptions& options) {
  const Mesh mesh = HeightField(
      [](float x, float z) { return kClipped.Holds(x, z) ? kClipped.height : ContainerWall(x, z); },
      [](float x, float z) {
        if (kClipped.Holds(x, z)) return Eigen::Vector3f(0.8f, 0.2f, 0.2f);
        if (ContainerWall(x, z) > 0) return Eigen::Vector3f(0.6f, 0.45f, 0.3f);
        return Eigen::Vector3f(0.5f, 0.5f, 0.5f);
      },
      -0.6f, 0.6f, -0.6f, 0.6f, 0.005f);
  const SurfaceGraph g = BuildSurfaceGraph(mesh);
  const std::vector<OrientedBox> boxes = {AxisBox({-0.32, -0.01, -0.17}, {0.05, 0.22, 0.17})};
  const SupportSurfaces support = FindSupportSurfaces(g, Reach(boxes));
  const std::vector<int32_t> segments = SegmentScene(g).NodesAt(options.segment_level);
  const std::vector<int32_t> owner = OwnSurfaces(g, support.surface, boxes, options, &segments);
  double block = 0, block_owned = 0, walls = 0, walls_owned = 0;
  for (int t = 0; t < g.size(); ++t) {
    const Eigen::Vector3f& c = g.centroid[t];
    if (c.y() < 0.005f) continue;
    const bool own = owner[t] == 0;
    if (kClipped.Holds(c.x(), c.z()) || Distance(kClipped, c.x(), c.z()) < 0.004f) {
      block += g.area[t];
      block_owned += own ? g.area[t] : 0.0;
    } else if ((Eigen::Vector2f(c.x(), c.z()) - kContainerCentre).norm() < 0.154f) {
      walls += g.area[t];
      walls_owned += own ? g.area[t] : 0.0;
    }
  }
  return {block_owned / block, walls_owned / walls};
}

TEST(OwnSurfaces, ALooseBoxDoesNotSeedTheWallsItClipsOfAnUnannotatedContainer) {
  const auto [block, walls] = ClippedContainerOwned(OwnershipOptions());
  EXPECT_GT(block, 0.97);
  EXPECT_LT(walls, 0.01);
  // Without the segment rule the box seeds the clipped pieces and floods along the walls as far
  // as its reach goes.
  OwnershipOptions off;
  off.segment_inside_fraction = 0;
  const auto [block_off, walls_off] = ClippedContainerOwned(off);
  EXPECT_GT(block_off, 0.97);
  EXPECT_GT(walls_off, 0.05);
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
  o = OwnershipOptions();
  o.base_inlier_m = 0;
  EXPECT_THROW(o.Validate(), OptionError);
  o = OwnershipOptions();
  o.base_clear_m = -0.01;
  EXPECT_THROW(o.Validate(), OptionError);
  o = OwnershipOptions();
  o.base_below_m = std::nan("");
  EXPECT_THROW(o.Validate(), OptionError);
  o = OwnershipOptions();
  o.segment_inside_fraction = 1.5;
  EXPECT_THROW(o.Validate(), OptionError);
  o = OwnershipOptions();
  o.segment_level = std::nan("");
  EXPECT_THROW(o.Validate(), OptionError);
  o = OwnershipOptions();
  o.segment_min_box_m = -0.01;
  EXPECT_THROW(o.Validate(), OptionError);
  SupportSurfaceOptions s;
  s.loose_inlier_m = 0.001;
  EXPECT_THROW(s.Validate(), OptionError);
}

// A triangle of block A's top, near its middle.
int TriangleOnTopOfA(const SurfaceGraph& g) {
  for (int t = 0; t < g.size(); ++t)
    if (g.centroid[t].y() > 0.299f && std::abs(g.centroid[t].x() + 0.15f) < 0.01f &&
        std::abs(g.centroid[t].z()) < 0.01f)
      return t;
  return -1;
}

TEST(SceneSegments, WithoutBoxesTheFloorIsSupportAndEachBlockIsASegment) {
  const Mesh mesh = TwoTouchingBlocks();
  const SurfaceGraph g = BuildSurfaceGraph(mesh);
  const SceneSegments s = SegmentScene(g);
  ASSERT_FALSE(s.planes.empty());
  EXPECT_NEAR(std::abs(s.planes[0].normal.y()), 1.0, 1e-3);
  for (size_t n = 0; n < s.nodes.size(); ++n) {  // levels never fall going up
    const SegmentNode& node = s.nodes[n];
    if (node.parent >= 0) EXPECT_GE(s.nodes[node.parent].level, node.level) << n;
  }
  const int top = TriangleOnTopOfA(g);
  ASSERT_GE(top, 0);
  const int node = s.NodeAt(top, SegmentFitOptions().level);
  ASSERT_GE(node, 0);
  // Of B, only the strip along the crease (its vertex normals lean into A's wall) may join A.
  int of_a = 0, of_b = 0, of_floor = 0, on_a = 0;
  for (int t : s.Triangles(node)) {
    const int owner = TrueOwner(mesh, t);
    of_a += owner == 0;
    of_b += owner == 1 && g.centroid[t].x() > 0.02f;
    of_floor += owner == -1;
  }
  for (int t = 0; t < g.size(); ++t) on_a += TrueOwner(mesh, t) == 0;
  EXPECT_EQ(of_b, 0);
  EXPECT_LT(of_floor, on_a / 20);   // the floor's triangles at the foot of A's walls
  EXPECT_GT(of_a, on_a * 9 / 10);   // A's top and walls are one segment
  EXPECT_EQ(s.NodeAt(0, 1e9), -1);  // a floor corner: support, in no segment
  for (const double level : {0.0, 1.0, SegmentFitOptions().level, 1e9}) {  // all at once
    const std::vector<int32_t> at = s.NodesAt(level);
    ASSERT_EQ(static_cast<int>(at.size()), g.size());
    for (int t = 0; t < g.size(); ++t) ASSERT_EQ(at[t], s.NodeAt(t, level)) << t << " " << level;
  }
  // Higher up, A and B merge: the hierarchy's root holds both.
  const std::vector<int> chain = s.Ancestors(top);
  int both = 0;
  for (int t : s.Triangles(chain.back())) both += TrueOwner(mesh, t) == 1;
  EXPECT_GT(both, 0);
}

TEST(SegmentFit, AClickOnABlockFitsItsBoxWithOrWithoutAPrior) {
  const Mesh mesh = TwoTouchingBlocks();
  const SurfaceGraph g = BuildSurfaceGraph(mesh);
  const SceneSegments s = SegmentScene(g);
  const int top = TriangleOnTopOfA(g);
  const Eigen::Vector3d size(kA.x1 - kA.x0, kA.height, kA.z1 - kA.z0);
  const Eigen::Vector3d centre((kA.x0 + kA.x1) / 2, kA.height / 2, 0);
  const Eigen::Vector3d prior(0.25, 0.35, 0.3);  // the class's size: near, not exact
  for (const Eigen::Vector3d* p : {static_cast<const Eigen::Vector3d*>(nullptr), &prior}) {
    const auto fit = FitSegment(g, s, top, Eigen::Vector3d::UnitY(), p);
    ASSERT_TRUE(fit);
    EXPECT_TRUE(fit->on_support);  // the bottom reaches down to the floor plane
    Eigen::Vector3d dims = fit->box.dimensions;
    if (dims.x() > dims.z()) std::swap(dims.x(), dims.z());  // the yaw is free
    EXPECT_LT((dims - size).cwiseAbs().maxCoeff(), 0.025) << dims.transpose();
    EXPECT_LT((fit->box.center - centre).norm(), 0.02) << fit->box.center.transpose();
  }
  EXPECT_FALSE(FitSegment(g, s, 0, Eigen::Vector3d::UnitY(), nullptr));  // the floor
  EXPECT_FALSE(FitSegment(g, s, g.size(), Eigen::Vector3d::UnitY(), nullptr));
}

// A floor (2 x 2 m) and the front half (z <= 0) of a bottle-like cylinder standing on it, radius
// 5 cm, 30 cm tall, open at the top: what cameras on one side see of a bottle.
Mesh HalfCylinderOnAFloor() {
  Mesh mesh;
  auto add = [&](const Eigen::Vector3f& p, const Eigen::Vector3f& n) {
    mesh.vertices.push_back(p);
    mesh.normals.push_back(n);
    mesh.colors.push_back(Eigen::Vector3f::Constant(0.5f));
    return static_cast<int>(mesh.vertices.size()) - 1;
  };
  const int cells = 100;
  for (int i = 0; i <= cells; ++i)
    for (int j = 0; j <= cells; ++j)
      add(Eigen::Vector3f(-1.0f + 0.02f * j, 0.0f, -1.0f + 0.02f * i), Eigen::Vector3f::UnitY());
  for (int i = 0; i < cells; ++i)
    for (int j = 0; j < cells; ++j) {
      const int v = i * (cells + 1) + j;
      mesh.triangles.emplace_back(v, v + cells + 1, v + 1);
      mesh.triangles.emplace_back(v + 1, v + cells + 1, v + cells + 2);
    }
  const int rings = 30, around = 16;
  const int first = static_cast<int>(mesh.vertices.size());
  for (int r = 0; r <= rings; ++r)
    for (int k = 0; k <= around; ++k) {
      const float a = static_cast<float>(M_PI + M_PI * k / around);  // z = 0.05 sin(a) <= 0
      const Eigen::Vector3f n(std::cos(a), 0.0f, std::sin(a));
      add(Eigen::Vector3f(0.05f * n.x(), 0.005f + 0.01f * r, 0.05f * n.z()), n);
    }
  for (int r = 0; r < rings; ++r)
    for (int k = 0; k < around; ++k) {
      const int v = first + r * (around + 1) + k;
      mesh.triangles.emplace_back(v, v + 1, v + around + 1);
      mesh.triangles.emplace_back(v + 1, v + around + 2, v + around + 1);
    }
  return mesh;
}

TEST(SegmentFit, AnObjectSeenFromOneSideGrowsTowardsThePriorOnItsUnseenSide) {
  const Mesh mesh = HalfCylinderOnAFloor();
  const SurfaceGraph g = BuildSurfaceGraph(mesh);
  const SceneSegments s = SegmentScene(g);
  int side = -1;  // a triangle at mid-height on the front
  for (int t = 0; t < g.size() && side < 0; ++t)
    if (std::abs(g.centroid[t].y() - 0.15f) < 0.01f && g.centroid[t].z() < -0.045f) side = t;
  ASSERT_GE(side, 0);
  const Eigen::Vector3d prior(0.1, 0.3, 0.1);
  const auto plain = FitSegment(g, s, side, Eigen::Vector3d::UnitY(), nullptr);
  const auto filled = FitSegment(g, s, side, Eigen::Vector3d::UnitY(), &prior);
  ASSERT_TRUE(plain && filled);
  EXPECT_TRUE(plain->on_support);
  EXPECT_NEAR(plain->box.dimensions.y(), 0.305, 0.015);
  EXPECT_NEAR(plain->box.dimensions.minCoeff(), 0.05, 0.01);  // only the front half was seen
  // The mean normal leans to -z: half the missing 5 cm grows on the +z side.
  const double plain_depth = plain->box.dimensions.x() + plain->box.dimensions.z();
  const double filled_depth = filled->box.dimensions.x() + filled->box.dimensions.z();
  EXPECT_NEAR(filled_depth - plain_depth, 0.025, 0.008);
  EXPECT_NEAR(filled->box.center.z() - plain->box.center.z(), 0.0125, 0.005);
}

// A floor (1.2 x 1.2 m) and what a low camera at one corner sees of a cabinet 40 x 25 cm, 30 cm
// tall: two of its walls, meeting at a rounded edge (radius 6 cm), in its own frame along x and
// z from the corner at the origin. The footprint is an L whose minimum-area rectangle lies along
// the L's diagonal; the walls face along the cabinet's sides. The whole scene turned by `yaw`.
Mesh TwoWallsOfACabinet(double yaw) {
  auto colour = [](float, float) { return Eigen::Vector3f(0.5f, 0.5f, 0.5f); };
  Mesh mesh =
      HeightField([](float, float) { return 0.0f; }, colour, -0.6f, 0.6f, -0.6f, 0.6f, 0.02f);
  std::vector<Eigen::Vector2f> path;  // the walls' foot, (x, z), 1 cm apart
  const float r = 0.06f;
  for (float x = 0.4f; x > r; x -= 0.01f) path.emplace_back(x, 0.0f);
  for (int k = 0; k <= 9; ++k) {
    const float a = static_cast<float>(M_PI / 2 * k / 9);
    path.emplace_back(r - r * std::sin(a), r - r * std::cos(a));
  }
  for (float z = r + 0.01f; z <= 0.25f; z += 0.01f) path.emplace_back(0.0f, z);
  const int first = static_cast<int>(mesh.vertices.size()), rows = 30;
  for (const Eigen::Vector2f& p : path)
    for (int h = 0; h <= rows; ++h) {
      mesh.vertices.emplace_back(p.x(), 0.01f * static_cast<float>(h), p.y());
      mesh.colors.push_back(Eigen::Vector3f(0.7f, 0.3f, 0.2f));
    }
  for (size_t i = 0; i + 1 < path.size(); ++i)
    for (int h = 0; h < rows; ++h) {
      const int a = first + static_cast<int>(i) * (rows + 1) + h, b = a + rows + 1;
      mesh.triangles.emplace_back(a, b, a + 1);
      mesh.triangles.emplace_back(a + 1, b, b + 1);
    }
  const Eigen::Matrix3f turn =
      Eigen::AngleAxisf(static_cast<float>(yaw), Eigen::Vector3f::UnitY()).toRotationMatrix();
  for (Eigen::Vector3f& v : mesh.vertices) v = turn * v;
  mesh.ComputeVertexNormals();
  return mesh;
}

// The angle (degrees, 0..45) between two upright boxes' x axes, a quarter turn being no turn.
double YawApart(const OrientedBox& a, const OrientedBox& b) {
  const Eigen::Vector3d xa = a.rotation * Eigen::Vector3d::UnitX();
  const Eigen::Vector3d xb = b.rotation * Eigen::Vector3d::UnitX();
  double d = std::fmod(
      std::abs(std::atan2(xa.z(), xa.x()) - std::atan2(xb.z(), xb.x())) * 180 / M_PI, 90.0);
  return std::min(d, 90.0 - d);
}

TEST(SegmentFit, TheSidesSetTheYawWhereTheFootprintsRectangleWouldLean) {
  const double yaw = 30 * M_PI / 180;
  const Mesh mesh = TwoWallsOfACabinet(yaw);
  const SurfaceGraph g = BuildSurfaceGraph(mesh);
  const SceneSegments s = SegmentScene(g);
  int wall = -1;  // a triangle of the long wall at mid-height
  const Eigen::Vector3f mid = Eigen::AngleAxisf(static_cast<float>(yaw), Eigen::Vector3f::UnitY()) *
                              Eigen::Vector3f(0.25f, 0.15f, 0.0f);
  for (int t = 0; t < g.size() && wall < 0; ++t)
    if ((g.centroid[t] - mid).norm() < 0.01f) wall = t;
  ASSERT_GE(wall, 0);
  OrientedBox truth;
  truth.rotation = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitY());
  truth.dimensions = Eigen::Vector3d(0.4, 0.3, 0.25);  // what the two walls span
  truth.center = truth.rotation * Eigen::Vector3d(0.2, 0.15, 0.125);
  SegmentFitOptions by_footprint;
  by_footprint.side_yaw_min_agreement = 1.01;
  const auto sides = FitSegment(g, s, wall, Eigen::Vector3d::UnitY(), nullptr);
  const auto footprint = FitSegment(g, s, wall, Eigen::Vector3d::UnitY(), nullptr, by_footprint);
  ASSERT_TRUE(sides && footprint);
  EXPECT_LT(YawApart(sides->box, truth), 2.0);
  EXPECT_GT(YawApart(footprint->box, truth), 5.0);  // what the sides are there for
  EXPECT_GT(UprightBoxIou(sides->box, truth, Eigen::Vector3d::UnitY()), 0.85);
}

TEST(Proposals, AreBoxedAtTheYawOfTheirSidesOnceChosen) {
  const double yaw = 30 * M_PI / 180;
  const Mesh mesh = TwoWallsOfACabinet(yaw);
  const SurfaceGraph g = BuildSurfaceGraph(mesh);
  const SceneSegments s = SegmentScene(g);
  const Eigen::Vector3d up = Eigen::Vector3d::UnitY();
  OrientedBox truth;
  truth.rotation = Eigen::AngleAxisd(yaw, up);
  truth.dimensions = Eigen::Vector3d(0.4, 0.3, 0.25);
  truth.center = truth.rotation * Eigen::Vector3d(0.2, 0.15, 0.125);
  const std::vector<Eigen::Vector3d> sizes = {truth.dimensions};
  ProposalOptions footprint_box;
  footprint_box.box_with_side_yaw = false;
  const std::vector<Proposal> sides = ProposeObjects(g, s, up, sizes);
  const std::vector<Proposal> footprint = ProposeObjects(g, s, up, sizes, footprint_box);
  ASSERT_EQ(sides.size(), 1u);
  ASSERT_EQ(footprint.size(), 1u);
  EXPECT_EQ(sides[0].node, footprint[0].node);  // the same choice,
  EXPECT_EQ(sides[0].score, footprint[0].score);
  EXPECT_LT(YawApart(sides[0].box, truth), 2.0);  // a better box
  EXPECT_GT(YawApart(footprint[0].box, truth), 5.0);
  EXPECT_GT(UprightBoxIou(sides[0].box, truth, up), 0.85);
}

TEST(Proposals, TwoTouchingBlocksGetOneBoxEachWithTheClassOfTheirSize) {
  const Mesh mesh = TwoTouchingBlocks();
  const SurfaceGraph g = BuildSurfaceGraph(mesh);
  const SceneSegments s = SegmentScene(g);
  const Eigen::Vector3d up = Eigen::Vector3d::UnitY();
  const std::vector<Eigen::Vector3d> sizes = {{0.6, 0.05, 0.6},    // a mat: neither block
                                              {0.3, 0.3, 0.3},     // A's size
                                              {0.25, 0.2, 0.24}};  // B's
  const std::vector<Proposal> proposals = ProposeObjects(g, s, up, sizes);
  const OrientedBox a = AxisBox({kA.x0, 0, kA.z0}, {kA.x1, kA.height, kA.z1});
  const OrientedBox b = AxisBox({kB.x0, 0, kB.z0}, {kB.x1, kB.height, kB.z1});
  ASSERT_EQ(proposals.size(), 2u);
  for (size_t i = 1; i < proposals.size(); ++i)
    EXPECT_GE(proposals[i - 1].score, proposals[i].score);  // best first
  for (const Proposal& p : proposals) {
    const double with_a = UprightBoxIou(p.box, a, up), with_b = UprightBoxIou(p.box, b, up);
    EXPECT_GT(std::max(with_a, with_b), 0.7) << p.box.dimensions.transpose();
    EXPECT_EQ(p.class_index, with_a > with_b ? 1 : 2);
    EXPECT_GT(p.score, 0.3);
    EXPECT_LE(p.score, 1.0);
  }
  EXPECT_NE(UprightBoxIou(proposals[0].box, a, up) > 0.7,
            UprightBoxIou(proposals[1].box, a, up) > 0.7);  // one each
  // The exact volume overlap of two upright boxes: half of A shifted by half its width.
  OrientedBox shifted = a;
  shifted.center.x() += 0.15;
  EXPECT_NEAR(UprightBoxIou(a, shifted, up), 1.0 / 3.0, 1e-6);
  shifted.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitX()));
  EXPECT_EQ(UprightBoxIou(a, shifted, up), 0.0);  // not upright
}

TEST(Proposals, TheWholeObjectReplacesAPartThatScoredBetterButNotAContainersContent) {
  const Eigen::Vector3d up = Eigen::Vector3d::UnitY();
  auto proposal = [](const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, double score) {
    Proposal p;
    p.box = AxisBox(lo, hi);
    p.score = score;
    return p;
  };
  // A scooter 80 cm long and tall and its stem at the front end, up to the top, classed better.
  const Proposal scooter = proposal({0, 0, 0}, {0.8, 0.8, 0.3}, 0.4);
  const Proposal stem = proposal({0.62, 0, 0.05}, {0.8, 0.79, 0.25}, 0.5);
  // An open container and a food item in its middle, away from its walls.
  const Proposal container = proposal({2, 0, 0}, {2.45, 0.2, 0.32}, 0.4);
  const Proposal food = proposal({2.18, 0.01, 0.12}, {2.26, 0.09, 0.2}, 0.5);
  const std::vector<Proposal> kept =
      SuppressOverlaps({stem, scooter, food, container}, up, ProposalOptions());
  ASSERT_EQ(kept.size(), 2u);
  EXPECT_GT(UprightBoxIou(kept[0].box, food.box, up), 0.99);     // best first
  EXPECT_GT(UprightBoxIou(kept[1].box, scooter.box, up), 0.99);  // in the stem's place
  ProposalOptions off;
  off.part_min_score_ratio = 0;
  const std::vector<Proposal> parts = SuppressOverlaps({stem, scooter}, up, off);
  ASSERT_EQ(parts.size(), 1u);
  EXPECT_GT(UprightBoxIou(parts[0].box, stem.box, up), 0.99);
  Proposal weak = scooter;
  weak.score = 0.3;  // under 0.65 of the stem's
  EXPECT_GT(
      UprightBoxIou(SuppressOverlaps({stem, weak}, up, ProposalOptions())[0].box, stem.box, up),
      0.99);
}

// A floor (2 x 2 m), a cabinet 40 x 30 cm and 50 cm tall, its top too small to be support, and a
// block 12 x 12 x 10 cm standing on that top.
Mesh BlockOnACabinet() {
  auto height = [](float x, float z) {
    if (std::abs(x) <= 0.06f && std::abs(z) <= 0.06f) return 0.6f;
    if (std::abs(x) <= 0.2f && std::abs(z) <= 0.15f) return 0.5f;
    return 0.0f;
  };
  auto colour = [](float x, float z) {
    return std::abs(x) <= 0.06f && std::abs(z) <= 0.06f ? Eigen::Vector3f(0.8f, 0.2f, 0.2f)
                                                        : Eigen::Vector3f(0.5f, 0.5f, 0.45f);
  };
  return HeightField(height, colour, -1.0f, 1.0f, -1.0f, 1.0f, 0.01f);
}

TEST(Proposals, AnObjectOnATopTooSmallForSupportStandsOnItAsOnALedge) {
  const Mesh mesh = BlockOnACabinet();
  const SurfaceGraph g = BuildSurfaceGraph(mesh);
  const SceneSegments s = SegmentScene(g);
  const Eigen::Vector3d up = Eigen::Vector3d::UnitY();
  int on_top = 0;  // the cabinet's top is no support plane
  for (int t = 0; t < g.size(); ++t) on_top += g.centroid[t].y() > 0.49f && s.support[t] >= 0;
  EXPECT_EQ(on_top, 0);
  const std::vector<Eigen::Vector3d> sizes = {{0.12, 0.1, 0.12}};
  const OrientedBox block = AxisBox({-0.06, 0.5, -0.06}, {0.06, 0.6, 0.06});
  auto best_iou = [&](const std::vector<Proposal>& proposals) {
    double best = 0;
    for (const Proposal& p : proposals) best = std::max(best, UprightBoxIou(p.box, block, up));
    return best;
  };
  EXPECT_GT(best_iou(ProposeObjects(g, s, up, sizes)), 0.7);  // down to the top, not the floor
  ProposalOptions no_ledges;
  no_ledges.ledge_margin_m = 0;
  EXPECT_LT(best_iou(ProposeObjects(g, s, up, sizes, no_ledges)), 0.5);
  ProposalOptions bad;
  bad.ledge_min_score = 2;
  EXPECT_THROW(ProposeObjects(g, s, up, sizes, bad), OptionError);
}

TEST(SceneUp, TheFloorsNormalNearTheCamerasUpIsUp) {
  // The two blocks on their floor, turned 20 degrees about x as a tilted first camera sees them.
  Mesh mesh = TwoTouchingBlocks();
  const Eigen::Matrix3f turn =
      Eigen::AngleAxisf(0.35f, Eigen::Vector3f::UnitX()).toRotationMatrix();
  for (Eigen::Vector3f& v : mesh.vertices) v = turn * v;
  for (Eigen::Vector3f& n : mesh.normals) n = turn * n;
  const SurfaceGraph g = BuildSurfaceGraph(mesh);
  const SceneSegments s = SegmentScene(g);
  // The hint is the camera's up, off by 20 degrees; the floor's normal is the answer.
  const auto up = EstimateUp(g, s, Eigen::Vector3d::UnitY());
  ASSERT_TRUE(up);
  EXPECT_GT(up->up.dot(turn.cast<double>() * Eigen::Vector3d::UnitY()), std::cos(0.01));
  EXPECT_NEAR(up->angle_to_hint_deg, 20.05, 0.6);
  EXPECT_GT(up->plane_area_m2, 3.5);
  // A camera upside down: the same plane, turned to its side.
  const auto down = EstimateUp(g, s, -Eigen::Vector3d::UnitY());
  ASSERT_TRUE(down);
  EXPECT_NEAR(down->up.dot(up->up), -1.0, 1e-9);
  // A hint along the floor: no plane within 60 degrees of it.
  EXPECT_FALSE(EstimateUp(g, s, Eigen::Vector3d::UnitX()));
}

TEST(SceneUp, TableTopsInPiecesOutweighALargerSlope) {
  // Two level pieces of 0.4 m^2 each, 28 cm apart in height, joined by a 35-degree slope of
  // 0.49 m^2: the larger single plane is the slope, the dominant direction the level one.
  const float rise = std::tan(35.0f * static_cast<float>(M_PI) / 180.0f);
  auto height = [rise](float x, float) { return std::clamp(x + 0.2f, 0.0f, 0.4f) * rise; };
  auto grey = [](float, float) { return Eigen::Vector3f(0.5f, 0.5f, 0.5f); };
  const Mesh mesh = testing::HeightField(height, grey, -0.6f, 0.6f, -0.5f, 0.5f, 0.01f);
  const SurfaceGraph g = BuildSurfaceGraph(mesh);
  const SceneSegments s = SegmentScene(g);  // 1.3 m^2 in all: planes of 0.15 m^2 are support
  ASSERT_GE(s.planes.size(), 3u);
  const auto up = EstimateUp(g, s, Eigen::Vector3d::UnitY());
  ASSERT_TRUE(up);
  EXPECT_GT(up->up.y(), std::cos(1.0 * M_PI / 180.0));
  EXPECT_EQ(up->planes, 2);
  EXPECT_NEAR(up->plane_area_m2, 0.8, 0.05);
}

TEST(SceneSegmentOptions, BadFieldsAreNamed) {
  SceneSegmentOptions o;
  o.gap_m = -1;
  try {
    o.Validate();
    FAIL();
  } catch (const OptionError& e) {
    EXPECT_NE(std::string(e.what()).find("gap_m"), std::string::npos);
  }
  SegmentFitOptions f;
  f.unseen_fill = 2;
  EXPECT_THROW(f.Validate(), OptionError);
  ProposalOptions p;
  p.levels.clear();
  EXPECT_THROW(p.Validate(), OptionError);
}

}  // namespace
}  // namespace scenelabel

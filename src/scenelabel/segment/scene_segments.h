// The scene split into object candidates, without any user box: the large planes (floor, walls,
// table tops) are support, and the rest is merged bottom-up over the surface graph into a
// hierarchy of segments. Two neighbouring segments merge in the order of how weak the boundary
// between them is: the mean, over the edges they share, of how much the surface folds there
// (inward folds, the valleys where an object meets its neighbour, count far more than ridges) and
// how much the colour changes. So an object's faces join before the object joins whatever it
// touches, and a crease the fusion blurred in one spot still separates two objects, which a flood
// fill would leak through. Every node of the hierarchy is a candidate: the fit walks up from the
// triangle under the cursor, the proposals take the nodes that look like objects.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "scenelabel/segment/support_surfaces.h"
#include "scenelabel/segment/surface_graph.h"

namespace scenelabel {

struct SceneSegmentOptions {
  // Support: planes of at least this area (an object's own flat faces are smaller), or, in a
  // small scan, of support_min_fraction of the whole mesh's area but no less than
  // support_min_small_m2: a close-range scan of a desk (2.4 m^2 in all) sees its table tops in
  // pieces of 0.15-0.45 m^2.
  double support_min_area_m2 = 0.7;
  double support_min_fraction = 0.06;
  double support_min_small_m2 = 0.15;
  // An edge's dissimilarity: (1 - cos(angle between the normals)) times the concave or convex
  // weight, plus colour_weight * |RGB difference| (colours in 0..1).
  double concave_weight = 50.0;
  double convex_weight = 2.0;
  double colour_weight = 3.0;
  // Segments smaller than this merge more readily (their boundary's cost scales with the square
  // root of their area over it): noise and small patches join their surroundings first.
  double small_area_m2 = 0.002;
  // Pieces of surface the fusion left apart but within gap_m of each other are neighbours whose
  // edges cost gap_cost (about a 25 degree inward fold).
  double gap_m = 0.02;
  double gap_cost = 4.0;

  void Validate() const;  // throws OptionError naming the field
};

struct SegmentNode {
  int32_t parent = -1;
  int32_t first_child = -1, second_child = -1;  // -1 for the leaves (the triangles)
  float level = 0.0f;  // the boundary cost its children merged at; never below theirs
  float area = 0.0f;   // m^2
};

struct SceneSegments {
  std::vector<int32_t> support;  // per triangle: index into planes, -1 = not support
  std::vector<Plane> planes;     // the support planes
  // Node t < triangle count is triangle t's leaf (support triangles stay single, unmerged);
  // the rest are merges, in the order they happened.
  std::vector<SegmentNode> nodes;

  // The largest ancestor of triangle t (itself included) whose level is at most `level`; -1 for
  // support.
  int NodeAt(int triangle, double level) const;
  // NodeAt(t, level) for every triangle t, in one pass over the hierarchy.
  std::vector<int32_t> NodesAt(double level) const;
  // The chain from triangle t's leaf up to its root.
  std::vector<int> Ancestors(int triangle) const;
  // Every triangle under node n.
  std::vector<int> Triangles(int node) const;
};

SceneSegments SegmentScene(const SurfaceGraph& graph, const SceneSegmentOptions& options = {});

}  // namespace scenelabel

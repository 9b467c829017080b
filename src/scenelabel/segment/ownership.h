// Which object each surface belongs to, decided by the geometry and the boxes together: every
// triangle gets one owner, a box or the background.
//
// The boxes are hints. Triangles inside one box and no other box's reach (and not on a support
// surface) seed that box; support surfaces and whatever lies beyond every box's reach seed the
// background, which spreads onto other surfaces within a box's reach only at a higher cost.
// Where boxes or their reaches overlap, nothing is seeded: the owners spread in from outside, and
// the creases between objects decide. A box never owns the surface its object stands on (the top
// of an annotated object beneath it, which continues beyond the box). A box whose surface lies
// mostly in such overlaps (an object inside another's box) seeds all of it where it is the smallest
// box, except just above what its object stands on. From the seeds, owners spread over the surface
// graph (Dijkstra, all at once), where a step costs its length, more where the surface folds
// inwards (the valley where an object meets its neighbour or the floor) and where the colour
// changes. A triangle belongs to whoever reaches it cheapest. So a surface in the overlap of two
// boxes goes to the object it continues smoothly from, a box drawn a little small still gets its
// object's top, and each object's region is connected to its seeds.
#pragma once

#include <cstdint>
#include <vector>

#include "scenelabel/geometry/oriented_box.h"
#include "scenelabel/segment/surface_graph.h"

namespace scenelabel {

struct OwnershipOptions {
  // How far beyond its box a box's surface may reach, per side: this fraction of the box's
  // dimension along that axis, plus, across the horizontal axes, how far the ends of a box drawn
  // turned by reach_yaw_deg about up (+y) move, clamped to [reach_min_m, reach_max_m].
  double reach_fraction = 0.15;
  double reach_yaw_deg = 10.0;
  double reach_min_m = 0.02;
  double reach_max_m = 0.08;
  // A step's cost is its length times 1 + weight * (1 - cos(angle between the normals)) (the
  // concave or the convex weight), + colour_weight * |RGB difference|.
  double concave_weight = 50.0;
  double convex_weight = 2.0;
  double colour_weight = 3.0;
  // A box is nested when less than this fraction of the surface inside it is its alone.
  double nested_fraction = 0.25;
  // The background's steps onto surfaces that are not support cost this many times more.
  double background_factor = 3.0;
  // What a box's object stands on is not its own: a surface facing up (within base_normal_deg)
  // at the box's bottom (within base_band_fraction of the box's height, at most base_band_max_m,
  // and base_inlier_m of one height), of at least base_min_area_m2, that lies mostly outside the
  // box (base_outside_fraction of its area) is never that box's: the top of the object beneath,
  // a board the scene's support missed. 0 turns this off.
  double base_outside_fraction = 0.5;
  double base_band_fraction = 0.25;
  double base_band_max_m = 0.02;
  double base_normal_deg = 20.0;
  double base_inlier_m = 0.006;
  double base_min_area_m2 = 0.002;
  // Where that surface is another object's top (mostly within the reach of a box whose bottom
  // lies base_object_height_m or more below it; not the floor at a neighbour's foot), the box
  // does not own what lies more than base_below_m below it outside the box either: the top's own
  // edge, rounded by the fused mesh, and the sides of the object beneath.
  double base_below_m = 0.001;
  double base_object_height_m = 0.03;
  // A nested box (see nested_fraction) seeds nothing within base_clear_m above such a top, nor
  // below it: where its object meets what it stands on (the rounded valley of the fused mesh, the
  // top's edge beside the foot), the flood decides, not the loose box's outline. 0: it seeds there.
  double base_clear_m = 0.015;
  // A box seeds nothing of a scene segment (scene_segments.h: the surface split at its creases
  // and colour edges, merged up to segment_level) that lies mostly outside every box (its area
  // inside this box is less than segment_inside_fraction of that area plus its area inside no
  // box) and is a small part of what the box holds (less than segment_share of it): the wall of
  // an unannotated container or block that a loose box clips. The flood may still bring such a
  // surface in where it continues the object's own. segment_inside_fraction 0 turns this off
  // (and OwnSurfaces needs no segments). A box narrower than segment_min_box_m across both of
  // its horizontal axes (a 1.5 cm pole's) has no such rule: the 1 cm mesh does not resolve it, and
  // the pieces of its coarse surface bulge out of the box.
  double segment_inside_fraction = 0.5;
  double segment_share = 0.25;
  double segment_level = 1.0;
  double segment_min_box_m = 0.03;

  void Validate() const;  // throws OptionError naming the field
};

// Box k's reach: the box grown by its reach per side (same centre and rotation).
OrientedBox BoxReach(const OrientedBox& box, const OwnershipOptions& options);

// Owner per triangle: a box index, or -1 for the background. `support` holds per triangle a
// support surface index or -1 (support_surfaces.h). `segments`, when given, holds per triangle
// its scene segment at options.segment_level (SceneSegments::NodesAt), -1 for none; without it the
// segment rule is off.
std::vector<int32_t> OwnSurfaces(const SurfaceGraph& graph, const std::vector<int32_t>& support,
                                 const std::vector<OrientedBox>& boxes,
                                 const OwnershipOptions& options = {},
                                 const std::vector<int32_t>* segments = nullptr);

}  // namespace scenelabel

// Support surfaces: the large planes objects stand on or lean against (floor, table tops,
// shelves, walls), found once for the whole scene mesh. A plane counts as support when a good
// part of it lies beyond every user box's reach (ownership.h: BoxReach): an annotated object's
// own flat face (a box's lid, a barrier's panel) lies within its box's reach and stays the
// object's.
#pragma once

#include <cstdint>
#include <vector>

#include "scenelabel/geometry/mesh.h"
#include "scenelabel/geometry/oriented_box.h"
#include "scenelabel/geometry/plane.h"
#include "scenelabel/segment/surface_graph.h"

namespace scenelabel {

struct SupportSurfaceOptions {
  // Growing a planar region: a neighbour joins when its normal is within max_angle_deg of the
  // region's plane and its centroid within inlier_m of it.
  double max_angle_deg = 15.0;
  double inlier_m = 0.008;
  // Then the region absorbs neighbours that lie on its plane more loosely (noise, small bumps),
  // and, once accepted, every triangle within its bounds that does so (patches cut off from it).
  double loose_angle_deg = 35.0;
  double loose_inlier_m = 0.012;
  double min_area_m2 = 0.04;
  // Support needs at least this much area beyond every box's reach, and this fraction of its
  // own area.
  double min_outside_area_m2 = 0.02;
  double min_outside_fraction = 0.3;

  void Validate() const;  // throws OptionError naming the field
};

struct SupportSurfaces {
  std::vector<int32_t> surface;  // per triangle: index into planes, -1 = not support
  std::vector<Plane> planes;
  std::vector<double> areas;  // m^2, per plane
};

// `reach`: the user boxes as far as their objects may reach (BoxReach).
SupportSurfaces FindSupportSurfaces(const SurfaceGraph& graph,
                                    const std::vector<OrientedBox>& reach,
                                    const SupportSurfaceOptions& options = {});

}  // namespace scenelabel

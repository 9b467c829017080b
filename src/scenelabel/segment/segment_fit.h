// A tight upright box around the scene segment under a triangle (scene_segments.h): what the
// studio's Shift+click and `scenelabel fit` do. The segment is the triangle's ancestor at a fixed
// merge level, or, given the class's size (metadata.json) as a soft prior, the ancestor whose box
// matches that size best, a level's cost added. Its box is the rectangle of its surface in the
// ground plane (with the parts under it in its column) at the yaw its side faces agree on, or the
// minimum-area one where they do not (a round object), from the support it stands
// on (the base the cameras never see, and the strip of the object within the support's tolerance)
// up to its top.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <vector>

#include "scenelabel/geometry/oriented_box.h"
#include "scenelabel/segment/scene_segments.h"

namespace scenelabel {

struct SegmentFitOptions {
  double level = 2.0;         // without a prior: the hit's segment at this merge level
  double max_level = 8.0;     // with a prior: candidates merged at most at this level
  double level_weight = 0.1;  // a candidate's score: size mismatch + level_weight * level
  // A segment whose lowest point is at most this far above a support plane below it stands on it.
  double base_gap_m = 0.05;
  double support_normal_deg = 30.0;  // support planes this close to horizontal carry objects
  // The footprint ignores the surface this close above the bottom (where the fusion flares it
  // out into the support), unless that surface reaches far beyond the rest.
  double footprint_clearance_m = 0.03;
  // The box's yaw is the one its side faces agree on (normals folded onto a quarter turn, their
  // resultant at least this fraction of their weight; 1.01 never), else the footprint's
  // minimum-area rectangle's.
  double side_yaw_min_agreement = 0.15;
  // With a prior: an object seen from one side only (the mean of its surface normals leans at
  // least unseen_min_bias along a horizontal box axis) and less than unseen_max_ratio of the
  // prior's extent along that axis grows by unseen_fill of the difference, on the unseen side.
  double unseen_fill = 0.5;
  // Parts under the segment but apart from it (a stool's legs): segments below it with at least
  // stack_min_inside of their triangles in the box's footprint column, grown by stack_margin_m,
  // join it.
  double stack_margin_m = 0.02;
  double stack_min_inside = 0.8;
  double unseen_min_bias = 0.25;
  double unseen_max_ratio = 1.0;
  double unseen_max_top_cover = 0.7;  // and whose up-facing surface covers less of its footprint

  void Validate() const;  // throws OptionError naming the field
};

struct SegmentFit {
  OrientedBox box;
  int node = -1;            // the chosen segment
  size_t triangles = 0;     // in it
  bool on_support = false;  // its bottom was extended to a support plane
};

// Empty when `triangle` is support or out of range. `prior_size` (box-frame extents, y up) may be
// null. `up` is the scene's up (unit).
std::optional<SegmentFit> FitSegment(const SurfaceGraph& graph, const SceneSegments& segments,
                                     int triangle, const Eigen::Vector3d& up,
                                     const Eigen::Vector3d* prior_size,
                                     const SegmentFitOptions& options = {});

// The box of one segment (with the parts under it), as FitSegment makes it at a level.
SegmentFit FitNode(const SurfaceGraph& graph, const SceneSegments& segments, int node,
                   const Eigen::Vector3d& up, const SegmentFitOptions& options = {});

// Shift+click with the class left to the fit: FitSegment with each class's size as the prior in
// turn, keeping the fit whose score (size mismatch to that class + level_weight * level) is
// lowest, and that class (*class_index, into class_sizes; -1 when no class has a size, and then
// the fit has no prior).
std::optional<SegmentFit> FitSegmentAnyClass(const SurfaceGraph& graph,
                                             const SceneSegments& segments, int triangle,
                                             const Eigen::Vector3d& up,
                                             const std::vector<Eigen::Vector3d>& class_sizes,
                                             int* class_index,
                                             const SegmentFitOptions& options = {});

// The studio's walk up (step > 0) or down (step < 0) the segment hierarchy at a fit's click: along
// the ancestors of `triangle` from `node` (one of them), the nearest larger or smaller segment
// whose box has an extent at least `min_change` (relative) larger or smaller than `current`'s.
// Going down stops at segments of min_area_m2. Empty at either end of the chain, or when `node` is
// not on it.
std::optional<SegmentFit> WalkSegments(const SurfaceGraph& graph, const SceneSegments& segments,
                                       int triangle, int node, int step, const Eigen::Vector3d& up,
                                       const OrientedBox& current, double min_change = 0.15,
                                       double min_area_m2 = 0.0005);

// How far box extents are from a class's size: the sum of |log ratio| of the heights and of the
// sorted horizontal extents (a box's yaw is free). 0 for a perfect match.
double SizeMismatch(const Eigen::Vector3d& dimensions, const Eigen::Vector3d& size);

}  // namespace scenelabel

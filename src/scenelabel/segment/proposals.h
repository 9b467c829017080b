// Automatic object proposals: a box for every object candidate standing on a support, from the
// scene segmentation (scene_segments.h), each with the class whose size fits it best and a score.
// The candidates are the segments at a few merge levels; each is boxed as the fit boxes it
// (FitNode) but at its footprint's yaw, must stand on a support and be of an object's size, and
// scores exp(-(size mismatch to its best class + level_weight * level)). Best first, a candidate
// is dropped when it overlaps one already kept (3D IoU, or most of it inside a kept one: a part
// of that object). The kept ones are then boxed again at the yaw of their side faces, as a
// Shift+click boxes them.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "scenelabel/geometry/oriented_box.h"
#include "scenelabel/segment/segment_fit.h"

namespace scenelabel {

inline SegmentFitOptions FootprintYawFit() {
  SegmentFitOptions fit;
  fit.side_yaw_min_agreement = 1.01;  // never
  return fit;
}

struct ProposalOptions {
  std::vector<double> levels = {0.5, 1.0, 2.0, 4.0, 8.0};
  double min_area_m2 = 0.002;  // of a candidate's surface
  double min_size_m = 0.03;    // its box's largest extent
  double max_size_m = 2.0;
  double max_iou = 0.3;              // overlap with a kept proposal that drops a candidate
  double max_inside_fraction = 0.6;  // of the candidate's volume inside a kept one
  // A candidate that holds one kept proposal (more than max_inside_fraction of it) and overlaps
  // no other replaces it when it scores at least part_min_score_ratio of it and the kept box
  // reaches at least part_min_faces of its four sides and top (within part_face_margin_m): the
  // whole object over a part of it that scored better (a scooter over its stem), while what stands
  // inside a container, away from its walls, stays. 0 switches it off.
  double part_min_score_ratio = 0.65;
  int part_min_faces = 2;
  double part_face_margin_m = 0.02;
  double min_score = 0.15;
  // A candidate that stands on no support plane may stand on a ledge: an up-facing surface of
  // another segment (a table top or shelf board too small to be support) within
  // fit.base_gap_m below its bottom, around its footprint grown by ledge_margin_m, covering at
  // least ledge_min_cover of the footprint's area. 0 switches ledges off.
  double ledge_margin_m = 0.03;
  double ledge_min_cover = 0.1;
  double ledge_min_score = 0.25;  // what a candidate on a ledge must score (min_score elsewhere)
  // Each candidate boxed as the fit boxes it, but with the footprint's minimum-area yaw: choosing
  // and scoring the candidates at the side faces' yaw cost the proposals precision on the test
  // seeds (0.70 -> 0.58, more candidates clearing the score), see docs/benchmarks.md.
  SegmentFitOptions fit = FootprintYawFit();
  // The kept proposals boxed again as the Shift+click fit boxes their segment (the side faces'
  // yaw where they agree); the choice, class and score stay. Test seeds: recall 0.90 -> 0.92,
  // precision 0.78 -> 0.81. false keeps the footprint's box.
  bool box_with_side_yaw = true;

  void Validate() const;  // throws OptionError naming the field
};

struct Proposal {
  OrientedBox box;
  int class_index = -1;  // into the class sizes given; -1 when none were
  double score = 0.0;
  int node = -1;  // the segment
};

// `class_sizes`: box-frame extents per class (metadata.json); empty proposes without classes
// (score from the level alone). Best score first.
std::vector<Proposal> ProposeObjects(const SurfaceGraph& graph, const SceneSegments& segments,
                                     const Eigen::Vector3d& up,
                                     const std::vector<Eigen::Vector3d>& class_sizes,
                                     const ProposalOptions& options = {});

// Best score first, a candidate that overlaps a kept proposal (3D IoU over max_iou, or more than
// max_inside_fraction of the smaller inside the other) goes, unless it is the whole of a kept
// part (part_min_score_ratio); what ProposeObjects ends with.
std::vector<Proposal> SuppressOverlaps(std::vector<Proposal> candidates, const Eigen::Vector3d& up,
                                       const ProposalOptions& options);

// 3D IoU of two boxes upright about the same `up` (their footprints' polygon intersection times
// the overlap of their height ranges); 0 when either is not upright.
double UprightBoxIou(const OrientedBox& a, const OrientedBox& b, const Eigen::Vector3d& up);

}  // namespace scenelabel

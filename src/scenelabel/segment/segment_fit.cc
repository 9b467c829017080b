#include "scenelabel/segment/segment_fit.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "scenelabel/util/error.h"

namespace scenelabel {
namespace {

// A segment's surface as it grows, and its tight upright box.
class UprightExtent {
 public:
  UprightExtent(const SurfaceGraph& graph, const SceneSegments& segments, const Eigen::Vector3d& up,
                const SegmentFitOptions& options)
      : g_(graph), s_(segments), up_(up.normalized()), o_(options) {
    gx_ = up_.unitOrthogonal();
    gz_ = gx_.cross(up_);
  }

  void Add(const std::vector<int>& triangles) {
    for (int t : triangles) {
      const Eigen::Vector3d p = g_.centroid[t].cast<double>();
      ground_.emplace_back(static_cast<float>(gx_.dot(p)), static_cast<float>(gz_.dot(p)));
      const double h = up_.dot(p);
      heights_.push_back(static_cast<float>(h));
      normal_sum_ += g_.area[t] * g_.normal[t].cast<double>();
      if (g_.normal[t].cast<double>().dot(up_) > 0.8) top_area_ += g_.area[t];
      AddSideNormal(g_.normal[t].cast<double>(), g_.area[t]);
      h_min_ = std::min(h_min_, h);
      h_max_ = std::max(h_max_, h);
      area_ += g_.area[t];
    }
  }

  double area() const { return area_; }
  double lowest() const { return h_min_; }  // along up
  // The area of the surface that faces up (a lid, a seat): seen from above, it covers the
  // footprint of a boxy object, little of a rounded one's.
  double top_area() const { return top_area_; }
  // The area-weighted mean of the surface's normals: near zero for an object seen all round,
  // towards the cameras for one seen from one side only.
  Eigen::Vector3d MeanNormal() const {
    return area_ > 0 ? Eigen::Vector3d(normal_sum_ / area_) : Eigen::Vector3d::Zero();
  }
  size_t size() const { return ground_.size(); }

  OrientedBox Box(bool* on_support) const {
    const std::optional<double> yaw = SideYaw();
    const cv::RotatedRect all = Rect(ground_, yaw);
    const std::optional<double> support = SupportBelow(all.center.x * gx_ + all.center.y * gz_);
    *on_support = support.has_value();
    const double bottom = support ? std::min(*support, h_min_) : h_min_;
    const cv::RotatedRect rect = Footprint(all, bottom, yaw);
    const Eigen::Vector3d foot = rect.center.x * gx_ + rect.center.y * gz_;
    const double angle = rect.angle * M_PI / 180.0;
    OrientedBox box;
    box.rotation = UprightRotation(up_, std::cos(angle) * gx_ + std::sin(angle) * gz_);
    box.dimensions =
        Eigen::Vector3d(std::max(0.005f, rect.size.width), std::max(0.005, h_max_ - bottom),
                        std::max(0.005f, rect.size.height));
    box.center = foot + up_ * ((bottom + h_max_) / 2);
    return box;
  }

 private:
  // Where a fused object meets its support the surface flares out over a few centimetres, which
  // would widen the box: the footprint is that of the points clear of the bottom, unless the low
  // points reach well beyond it (a real base, as under a lamp).
  cv::RotatedRect Footprint(const cv::RotatedRect& all, double bottom,
                            const std::optional<double>& yaw) const {
    std::vector<cv::Point2f> high;
    const double clear = bottom + o_.footprint_clearance_m;
    for (size_t i = 0; i < ground_.size(); ++i)
      if (heights_[i] > clear) high.push_back(ground_[i]);
    if (high.size() < 30) return all;
    const cv::RotatedRect top = Rect(high, yaw);
    const float grow = 2 * static_cast<float>(o_.footprint_clearance_m);
    auto long_side = [](const cv::RotatedRect& r) { return std::max(r.size.width, r.size.height); };
    auto short_side = [](const cv::RotatedRect& r) {
      return std::min(r.size.width, r.size.height);
    };
    return long_side(all) - long_side(top) < grow && short_side(all) - short_side(top) < grow ? top
                                                                                              : all;
  }

  // The side faces' normals, folded onto a quarter turn (a box's four sides are one direction):
  // each adds its area times its horizontal length squared at four times its angle in the ground
  // plane.
  void AddSideNormal(const Eigen::Vector3d& n, double area) {
    const double x = gx_.dot(n), z = gz_.dot(n), horizontal = x * x + z * z;
    if (horizontal < 0.25) return;  // within 60 degrees of up or down: not a side
    const double a = 4 * std::atan2(z, x);
    side_sum_ += area * horizontal * Eigen::Vector2d(std::cos(a), std::sin(a));
    side_weight_ += area * horizontal;
  }

  // The yaw (radians in the ground plane, from gx towards gz) the sides face, when they agree:
  // the resultant of the folded normals is at least side_yaw_min_agreement of their weight. A
  // round object's sides face every way and give none; then the footprint's minimum-area
  // rectangle sets the yaw.
  std::optional<double> SideYaw() const {
    const double agreement = side_weight_ > 0 ? side_sum_.norm() / side_weight_ : 0.0;
    if (agreement < o_.side_yaw_min_agreement) return std::nullopt;
    return std::atan2(side_sum_.y(), side_sum_.x()) / 4;
  }

  // The ground-plane rectangle of `points`: at `yaw` when given, else of minimum area.
  static cv::RotatedRect Rect(const std::vector<cv::Point2f>& points,
                              const std::optional<double>& yaw) {
    if (!yaw || points.empty()) return cv::minAreaRect(points);
    const double c = std::cos(*yaw), s = std::sin(*yaw);
    double u0 = 1e18, u1 = -1e18, v0 = 1e18, v1 = -1e18;
    for (const cv::Point2f& p : points) {
      const double u = c * p.x + s * p.y, v = -s * p.x + c * p.y;
      u0 = std::min(u0, u), u1 = std::max(u1, u), v0 = std::min(v0, v), v1 = std::max(v1, v);
    }
    const double cu = (u0 + u1) / 2, cv = (v0 + v1) / 2;
    return cv::RotatedRect(
        cv::Point2f(static_cast<float>(c * cu - s * cv), static_cast<float>(s * cu + c * cv)),
        cv::Size2f(static_cast<float>(u1 - u0), static_cast<float>(v1 - v0)),
        static_cast<float>(*yaw * 180.0 / M_PI));
  }

  // The height (along up) of the highest near-horizontal support plane just below the lowest
  // point, at the footprint's centre `foot` (a ground-plane point).
  std::optional<double> SupportBelow(const Eigen::Vector3d& foot) const {
    const double cos_max = std::cos(o_.support_normal_deg * M_PI / 180.0);
    std::optional<double> best;
    for (const Plane& plane : s_.planes) {
      const double facing = plane.normal.dot(up_);
      if (std::abs(facing) < cos_max) continue;
      const double height = (plane.offset - plane.normal.dot(foot)) / facing;
      const double gap = h_min_ - height;
      if (gap < -0.01 || gap > o_.base_gap_m) continue;
      if (!best || height > *best) best = height;
    }
    return best;
  }

  const SurfaceGraph& g_;
  const SceneSegments& s_;
  const Eigen::Vector3d up_;
  const SegmentFitOptions& o_;
  Eigen::Vector3d gx_, gz_;
  std::vector<cv::Point2f> ground_;
  std::vector<float> heights_;
  double h_min_ = 1e18, h_max_ = -1e18, area_ = 0, top_area_ = 0;
  Eigen::Vector3d normal_sum_ = Eigen::Vector3d::Zero();
  Eigen::Vector2d side_sum_ = Eigen::Vector2d::Zero();
  double side_weight_ = 0;
};

// An object seen from one side only (a bottle's front half) has a footprint too shallow along
// the axes its surface faces: where the prior is larger along such an axis, the box grows by a
// fraction of the difference on the side the surface turns away from (the side never seen).
void FillUnseenSide(const Eigen::Vector3d& mean_normal, const Eigen::Vector3d& prior,
                    const SegmentFitOptions& o, OrientedBox* box) {
  double prior_x = std::max(prior.x(), prior.z()), prior_z = std::min(prior.x(), prior.z());
  if (box->dimensions.x() < box->dimensions.z()) std::swap(prior_x, prior_z);
  const std::pair<int, double> axes[2] = {{0, prior_x}, {2, prior_z}};
  for (const auto& [axis, extent] : axes) {
    const double seen = box->dimensions[axis];
    const Eigen::Vector3d direction = box->rotation * Eigen::Vector3d::Unit(axis);
    const double bias = mean_normal.dot(direction);  // > 0: the + side faces the cameras
    if (seen >= o.unseen_max_ratio * extent || std::abs(bias) < o.unseen_min_bias) continue;
    const double grow = o.unseen_fill * (extent - seen);
    box->dimensions[axis] += grow;
    box->center -= (bias > 0 ? 1.0 : -1.0) * direction * (grow / 2);
  }
}

// Parts of the object under the segment but apart from it (a stool's legs under its seat, whose
// tops the cameras never saw): the segments, at the chosen level, that lie almost wholly within
// the box's footprint column (grown by stack_margin_m) and below the segment (what stands on top
// is another object). Returns whether any was added to `extent`.
bool AddStackedParts(const SceneSegments& segments, const SurfaceGraph& graph,
                     const SegmentFit& fit, const Eigen::Vector3d& up, const SegmentFitOptions& o,
                     UprightExtent* extent) {
  const OrientedBox& box = fit.box;
  const Eigen::Quaterniond inverse = box.rotation.conjugate();
  const double half_x = box.dimensions.x() / 2 + o.stack_margin_m;
  const double half_z = box.dimensions.z() / 2 + o.stack_margin_m;
  auto in_column = [&](int t) {
    const Eigen::Vector3d local = inverse * (graph.centroid[t].cast<double>() - box.center);
    return std::abs(local.x()) <= half_x && std::abs(local.z()) <= half_z;
  };
  const double level = std::max<double>(o.level, segments.nodes[fit.node].level);
  std::vector<char> chosen(graph.size(), 0);
  for (int t : segments.Triangles(fit.node)) chosen[t] = 1;
  std::vector<char> tried(segments.nodes.size(), 0);
  bool added = false;
  for (int t = 0; t < graph.size(); ++t) {
    if (chosen[t] || segments.support[t] >= 0 || !in_column(t)) continue;
    const int node = segments.NodeAt(t, level);
    if (tried[node]) continue;
    tried[node] = 1;
    const std::vector<int> part = segments.Triangles(node);
    const long inside = std::count_if(part.begin(), part.end(), in_column);
    if (inside < o.stack_min_inside * static_cast<double>(part.size())) continue;
    double top = -1e18;
    for (int p : part) top = std::max(top, up.dot(graph.centroid[p].cast<double>()));
    if (top > extent->lowest() + o.stack_margin_m) continue;  // on top: another object
    std::vector<int> fresh;
    for (int p : part)
      if (!chosen[p]) {
        chosen[p] = 1;
        fresh.push_back(p);
      }
    extent->Add(fresh);
    added = true;
  }
  return added;
}

// A candidate: segment `node`'s box (its surface in `extent`), grown by the parts stacked in its
// column, with what the unseen-side fill needs.
struct Candidate {
  SegmentFit fit;
  Eigen::Vector3d mean_normal = Eigen::Vector3d::Zero();
  double top_cover = 1;  // up-facing area over the footprint's area
};

Candidate Evaluate(const SurfaceGraph& graph, const SceneSegments& segments, int node,
                   const Eigen::Vector3d& up, UprightExtent extent, const SegmentFitOptions& o) {
  Candidate c;
  c.fit.node = node;
  c.fit.box = extent.Box(&c.fit.on_support);
  if (AddStackedParts(segments, graph, c.fit, up, o, &extent))
    c.fit.box = extent.Box(&c.fit.on_support);
  c.fit.triangles = extent.size();
  c.mean_normal = extent.MeanNormal();
  const Eigen::Vector3d& d = c.fit.box.dimensions;
  c.top_cover = extent.top_area() / std::max(1e-9, d.x() * d.z());
  return c;
}

SegmentFit FitAtLevel(const SurfaceGraph& graph, const SceneSegments& segments, int node,
                      const Eigen::Vector3d& up, const SegmentFitOptions& o) {
  UprightExtent extent(graph, segments, up, o);
  extent.Add(segments.Triangles(node));
  return Evaluate(graph, segments, node, up, std::move(extent), o).fit;
}

// Walks up from the triangle's leaf, scoring the box at every step where the surface grew by a
// sixth, until the level or the size is out of bounds.
SegmentFit FitWithPrior(const SurfaceGraph& graph, const SceneSegments& segments, int triangle,
                        const Eigen::Vector3d& up, const Eigen::Vector3d& prior,
                        const SegmentFitOptions& o, double* score_out = nullptr) {
  UprightExtent extent(graph, segments, up, o);
  const std::vector<int> chain = segments.Ancestors(triangle);
  const double too_big = 3.0 * prior.maxCoeff();
  Candidate best;
  double best_score = 1e18, scored_area = 0;
  for (size_t i = 0; i < chain.size(); ++i) {
    const SegmentNode& node = segments.nodes[chain[i]];
    if (i > 0 && node.level > o.max_level) break;
    if (i == 0) {
      extent.Add({triangle});
    } else {
      const int sibling = node.first_child == chain[i - 1] ? node.second_child : node.first_child;
      extent.Add(segments.Triangles(sibling));
    }
    const bool last = i + 1 == chain.size() || segments.nodes[chain[i + 1]].level > o.max_level;
    if (extent.area() < scored_area * 7.0 / 6.0 && !last) continue;
    scored_area = extent.area();
    const Candidate c = Evaluate(graph, segments, chain[i], up, extent, o);
    const double score = SizeMismatch(c.fit.box.dimensions, prior) + o.level_weight * node.level;
    if (score < best_score) {
      best_score = score;
      best = c;
    }
    if (c.fit.box.dimensions.maxCoeff() > too_big) break;
  }
  if (best.top_cover < o.unseen_max_top_cover)
    FillUnseenSide(best.mean_normal, prior, o, &best.fit.box);
  if (score_out) *score_out = best_score;
  return best.fit;
}

}  // namespace

void SegmentFitOptions::Validate() const {
  if (!(level >= 0 && level <= 1000)) throw OptionError("level", "a level in 0..1000");
  if (!(max_level >= 0 && max_level <= 1000)) throw OptionError("max_level", "a level in 0..1000");
  if (!(level_weight >= 0 && level_weight <= 100))
    throw OptionError("level_weight", "a weight in 0..100");
  if (!(base_gap_m >= 0 && base_gap_m <= 1)) throw OptionError("base_gap_m", "metres in 0..1");
  if (!(footprint_clearance_m >= 0 && footprint_clearance_m <= 1))
    throw OptionError("footprint_clearance_m", "metres in 0..1");
  if (!(unseen_fill >= 0 && unseen_fill <= 1))
    throw OptionError("unseen_fill", "a fraction in 0..1");
  if (!(unseen_max_ratio >= 0 && unseen_max_ratio <= 1))
    throw OptionError("unseen_max_ratio", "a fraction in 0..1");
  if (!(unseen_max_top_cover >= 0 && unseen_max_top_cover <= 10))
    throw OptionError("unseen_max_top_cover", "a fraction in 0..10");
  if (!(unseen_min_bias >= 0 && unseen_min_bias <= 1))
    throw OptionError("unseen_min_bias", "a fraction in 0..1");
  if (!(stack_margin_m >= 0 && stack_margin_m <= 1))
    throw OptionError("stack_margin_m", "metres in 0..1");
  if (!(stack_min_inside >= 0 && stack_min_inside <= 1))
    throw OptionError("stack_min_inside", "a fraction in 0..1");
  if (!(side_yaw_min_agreement >= 0 && side_yaw_min_agreement <= 1.01))
    throw OptionError("side_yaw_min_agreement", "a fraction in 0..1 (above 1: never)");
  if (!(support_normal_deg > 0 && support_normal_deg < 90))
    throw OptionError("support_normal_deg", "degrees in (0, 90)");
}

double SizeMismatch(const Eigen::Vector3d& dims, const Eigen::Vector3d& prior) {
  auto ratio = [](double a, double b) {
    return std::abs(std::log(std::max(a, 1e-3) / std::max(b, 1e-3)));
  };
  return ratio(dims.y(), prior.y()) +
         ratio(std::max(dims.x(), dims.z()), std::max(prior.x(), prior.z())) +
         ratio(std::min(dims.x(), dims.z()), std::min(prior.x(), prior.z()));
}

SegmentFit FitNode(const SurfaceGraph& graph, const SceneSegments& segments, int node,
                   const Eigen::Vector3d& up, const SegmentFitOptions& options) {
  options.Validate();
  return FitAtLevel(graph, segments, node, up, options);
}

namespace {

// Whether some extent of `b`, sorted (heights apart from the horizontal ones), is at least
// `change` larger (grow) or smaller than `a`'s.
bool ExtentsChanged(const Eigen::Vector3d& a, const Eigen::Vector3d& b, bool grow, double change) {
  const std::array<double, 3> sa = {std::max(a.x(), a.z()), std::min(a.x(), a.z()), a.y()};
  const std::array<double, 3> sb = {std::max(b.x(), b.z()), std::min(b.x(), b.z()), b.y()};
  for (int i = 0; i < 3; ++i) {
    if (grow && sb[i] >= sa[i] * (1 + change)) return true;
    if (!grow && sb[i] * (1 + change) <= sa[i]) return true;
  }
  return false;
}

}  // namespace

std::optional<SegmentFit> WalkSegments(const SurfaceGraph& graph, const SceneSegments& segments,
                                       int triangle, int node, int step, const Eigen::Vector3d& up,
                                       const OrientedBox& current, double min_change,
                                       double min_area_m2) {
  const std::vector<int> chain = segments.Ancestors(triangle);
  const auto at = std::find(chain.begin(), chain.end(), node);
  if (at == chain.end() || step == 0) return std::nullopt;
  const bool grow = step > 0;
  const float area = segments.nodes[node].area;
  std::ptrdiff_t i = at - chain.begin();
  for (i += grow ? 1 : -1; i >= 0 && i < static_cast<std::ptrdiff_t>(chain.size());
       i += grow ? 1 : -1) {
    const SegmentNode& n = segments.nodes[chain[i]];
    if (!grow && n.area < min_area_m2) break;
    // Boxes only change where the area does: skip the merges of small pieces.
    if (grow ? n.area < area * 1.05f : n.area * 1.05f > area) continue;
    SegmentFit fit = FitNode(graph, segments, chain[i], up);
    if (ExtentsChanged(current.dimensions, fit.box.dimensions, grow, min_change)) return fit;
  }
  return std::nullopt;
}

std::optional<SegmentFit> FitSegment(const SurfaceGraph& graph, const SceneSegments& segments,
                                     int triangle, const Eigen::Vector3d& up,
                                     const Eigen::Vector3d* prior_size,
                                     const SegmentFitOptions& options) {
  options.Validate();
  if (triangle < 0 || triangle >= graph.size() || segments.support[triangle] >= 0)
    return std::nullopt;
  if (prior_size && prior_size->minCoeff() > 0)
    return FitWithPrior(graph, segments, triangle, up, *prior_size, options);
  return FitAtLevel(graph, segments, segments.NodeAt(triangle, options.level), up, options);
}

std::optional<SegmentFit> FitSegmentAnyClass(const SurfaceGraph& graph,
                                             const SceneSegments& segments, int triangle,
                                             const Eigen::Vector3d& up,
                                             const std::vector<Eigen::Vector3d>& class_sizes,
                                             int* class_index, const SegmentFitOptions& options) {
  options.Validate();
  *class_index = -1;
  if (triangle < 0 || triangle >= graph.size() || segments.support[triangle] >= 0)
    return std::nullopt;
  std::optional<SegmentFit> best;
  double best_score = 1e18;
  for (size_t c = 0; c < class_sizes.size(); ++c) {
    if (!(class_sizes[c].minCoeff() > 0)) continue;
    double score = 0;
    SegmentFit fit = FitWithPrior(graph, segments, triangle, up, class_sizes[c], options, &score);
    if (score < best_score) {
      best_score = score;
      best = fit;
      *class_index = static_cast<int>(c);
    }
  }
  if (!best) return FitSegment(graph, segments, triangle, up, nullptr, options);
  return best;
}

}  // namespace scenelabel

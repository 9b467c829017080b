#include "scenelabel/segment/ownership.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <queue>
#include <unordered_map>

#include "scenelabel/util/error.h"

namespace scenelabel {
namespace {

constexpr int kBackground = -1;

// Per triangle: the boxes whose reach and whose box hold its centroid.
struct BoxMembership {
  std::vector<std::vector<int>> in_reach;  // per triangle, box indices
  std::vector<int> box_count;              // how many boxes hold it
  std::vector<int> smallest_box;           // the smallest box holding it, -1 when none
  // Inside one box and within no other box's reach, as the boxes are drawn (ExcludeBases leaves
  // it as it is: the top an object stands on does not become the seeds of the object beneath,
  // right at the first one's foot).
  std::vector<char> exclusive;
  // Per box, what its object stands on (ExcludeBases) when that is another annotated object's
  // top: the up direction and the base's height along it (world); has_base 0 where there is no
  // base or it is not such a top.
  std::vector<char> has_base;
  std::vector<Eigen::Vector3f> base_up;
  std::vector<float> base_height;
};

// Sets how many of the boxes whose reach holds triangle t (centroid c) hold it too, and the
// smallest of them.
void CountHoldingBoxes(const std::vector<OrientedBox>& boxes, const Eigen::Vector3d& c, int t,
                       BoxMembership* m) {
  m->box_count[t] = 0;
  m->smallest_box[t] = -1;
  for (const int k : m->in_reach[t]) {
    if (!boxes[k].Contains(c)) continue;
    ++m->box_count[t];
    const int s = m->smallest_box[t];
    if (s < 0 || boxes[k].Volume() < boxes[s].Volume()) m->smallest_box[t] = k;
  }
}

BoxMembership FindMembership(const SurfaceGraph& g, const std::vector<OrientedBox>& boxes,
                             const OwnershipOptions& options) {
  const int n = g.size();
  BoxMembership m;
  m.in_reach.resize(n);
  m.box_count.assign(n, 0);
  m.smallest_box.assign(n, -1);
  std::vector<OrientedBox> reach;
  std::vector<Eigen::AlignedBox3d> bounds;
  for (const OrientedBox& b : boxes) {
    reach.push_back(BoxReach(b, options));
    bounds.push_back(reach.back().WorldBounds());
  }
  tbb::parallel_for(0, n, [&](int t) {
    const Eigen::Vector3d c = g.centroid[t].cast<double>();
    for (int k = 0; k < static_cast<int>(boxes.size()); ++k)
      if (bounds[k].contains(c) && reach[k].Contains(c)) m.in_reach[t].push_back(k);
    CountHoldingBoxes(boxes, c, t, &m);
  });
  m.exclusive.assign(n, 0);
  for (int t = 0; t < n; ++t) m.exclusive[t] = m.box_count[t] == 1 && m.in_reach[t].size() == 1;
  return m;
}

// The box axis nearest the world's up (+y): the one a yaw turns about.
int UpAxis(const OrientedBox& box) {
  int up = 0;
  box.rotation.toRotationMatrix().row(1).cwiseAbs().maxCoeff(&up);
  return up;
}

bool HasBox(const std::vector<int>& boxes, int k) {
  return std::find(boxes.begin(), boxes.end(), k) != boxes.end();
}

// The height (above the box's bottom) with the most candidate area within `inlier` of it, from
// the candidates' areas in 1 mm bins.
double BusiestHeight(const std::map<int, double>& bins, double inlier) {
  const int w = static_cast<int>(std::lround(inlier / 0.001));
  double best_area = -1, best = 0;
  for (const auto& [b, unused] : bins) {
    double area = 0;
    for (auto it = bins.lower_bound(b - w); it != bins.end() && it->first <= b + w; ++it)
      area += it->second;
    if (area > best_area) {
      best_area = area;
      best = (b + 0.5) * 0.001;
    }
  }
  return best;
}

// The triangles of what box k's object stands on (OwnershipOptions::base_*): facing up at the
// box's bottom, at one height, mostly outside the box. Empty when there is no such surface.
struct BaseSurface {
  std::vector<int> triangles;
  Eigen::Vector3f up = Eigen::Vector3f::UnitY();
  float height = 0;  // of the surface along up (world)
};

BaseSurface BaseTriangles(const SurfaceGraph& g, const std::vector<int32_t>& support,
                          const BoxMembership& m, const OrientedBox& box, int k,
                          const OwnershipOptions& o) {
  const int a = UpAxis(box);
  Eigen::Vector3f up = box.rotation.toRotationMatrix().col(a).cast<float>();
  if (up.y() < 0) up = -up;
  const Eigen::Vector3f bottom =
      box.center.cast<float>() - up * static_cast<float>(box.dimensions[a] / 2);
  const double band = std::min(o.base_band_fraction * box.dimensions[a], o.base_band_max_m);
  const float min_cos = static_cast<float>(std::cos(o.base_normal_deg * M_PI / 180.0));
  std::vector<int> candidates;
  std::vector<float> heights;
  std::map<int, double> bins;
  for (int t = 0; t < g.size(); ++t) {
    if (support[t] >= 0 || g.normal[t].dot(up) < min_cos || !HasBox(m.in_reach[t], k)) continue;
    const float h = (g.centroid[t] - bottom).dot(up);
    if (std::abs(h) > band) continue;
    candidates.push_back(t);
    heights.push_back(h);
    bins[static_cast<int>(std::floor(h / 0.001f))] += g.area[t];
  }
  if (candidates.empty()) return {};
  const double level = BusiestHeight(bins, o.base_inlier_m);
  BaseSurface out;
  out.up = up;
  out.height = up.dot(bottom) + static_cast<float>(level);
  std::vector<int>& base = out.triangles;
  double area = 0, outside = 0;
  for (size_t i = 0; i < candidates.size(); ++i) {
    if (std::abs(heights[i] - level) > o.base_inlier_m) continue;
    const int t = candidates[i];
    base.push_back(t);
    area += g.area[t];
    if (!box.Contains(g.centroid[t].cast<double>())) outside += g.area[t];
  }
  if (area < o.base_min_area_m2 || outside < o.base_outside_fraction * area) return {};
  return out;
}

// Whether most of box k's base (by area) lies within the reach of another box whose bottom is
// at least base_object_height_m below it: the top of an annotated object beneath, not the floor
// at a neighbour's foot.
bool BaseOnAnotherObject(const SurfaceGraph& g, const BoxMembership& m,
                         const std::vector<OrientedBox>& boxes, int k, const BaseSurface& base,
                         const OwnershipOptions& o) {
  double area = 0, held = 0;
  for (const int t : base.triangles) {
    area += g.area[t];
    for (const int j : m.in_reach[t]) {
      const OrientedBox& b = boxes[j];
      const float bottom =
          base.up.dot(b.center.cast<float>()) - static_cast<float>(b.dimensions[UpAxis(b)] / 2);
      if (j != k && base.height - bottom >= static_cast<float>(o.base_object_height_m)) {
        held += g.area[t];
        break;
      }
    }
  }
  return area > 0 && held >= 0.5 * area;
}

// Takes each box off the surface its object stands on, and off what lies below that surface
// outside the box (its rounded edge, the sides of the object beneath): neither its reach nor its
// box holds them.
void ExcludeBases(const SurfaceGraph& g, const std::vector<int32_t>& support,
                  const std::vector<OrientedBox>& boxes, const OwnershipOptions& o,
                  BoxMembership* m) {
  m->has_base.assign(boxes.size(), 0);
  m->base_up.assign(boxes.size(), Eigen::Vector3f::UnitY());
  m->base_height.assign(boxes.size(), 0.0f);
  if (o.base_outside_fraction <= 0) return;
  std::vector<BaseSurface> bases(boxes.size());
  tbb::parallel_for(size_t{0}, boxes.size(), [&](size_t k) {
    bases[k] = BaseTriangles(g, support, *m, boxes[k], static_cast<int>(k), o);
  });
  for (size_t k = 0; k < boxes.size(); ++k) {  // on the reaches as drawn, for every box alike
    m->has_base[k] = BaseOnAnotherObject(g, *m, boxes, static_cast<int>(k), bases[k], o);
    m->base_up[k] = bases[k].up;
    m->base_height[k] = bases[k].height;
  }
  std::vector<char> off(g.size(), 0);
  for (size_t k = 0; k < boxes.size(); ++k) {
    for (const int t : bases[k].triangles) {
      std::vector<int>& reach = m->in_reach[t];
      reach.erase(std::remove(reach.begin(), reach.end(), static_cast<int>(k)), reach.end());
      off[t] = 1;
    }
  }
  tbb::parallel_for(0, g.size(), [&](int t) {
    const Eigen::Vector3d c = g.centroid[t].cast<double>();
    std::vector<int>& reach = m->in_reach[t];
    const size_t before = reach.size();
    reach.erase(std::remove_if(reach.begin(), reach.end(),
                               [&](int k) {
                                 return m->has_base[k] &&
                                        g.centroid[t].dot(m->base_up[k]) <
                                            m->base_height[k] - o.base_below_m &&
                                        !boxes[k].Contains(c);
                               }),
                reach.end());
    if (off[t] || reach.size() != before) CountHoldingBoxes(boxes, c, t, m);
  });
}

// Inside one box and within no other box's reach: surely that box's (smallest_box), unless it is
// support or the box's base.
bool Exclusive(const BoxMembership& m, int t) { return m.exclusive[t] != 0; }

// Boxes whose surface lies mostly where other boxes reach too (an object inside another's box):
// they seed everything inside them where they are the smallest box.
std::vector<char> NestedBoxes(const SurfaceGraph& g, const std::vector<int32_t>& support,
                              const BoxMembership& m, size_t num_boxes,
                              const OwnershipOptions& options) {
  std::vector<double> exclusive(num_boxes, 0.0), inside(num_boxes, 0.0);
  for (int t = 0; t < g.size(); ++t) {
    const int k = m.smallest_box[t];
    if (support[t] >= 0 || k < 0) continue;
    inside[k] += g.area[t];
    if (Exclusive(m, t)) exclusive[k] += g.area[t];
  }
  std::vector<char> nested(num_boxes, 0);
  for (size_t k = 0; k < num_boxes; ++k)
    nested[k] = inside[k] > 0 && exclusive[k] < options.nested_fraction * inside[k];
  return nested;
}

// Whether triangle t lies within base_clear_m above box k's base (or below it): where the object
// meets what it stands on, which the flood, not a nested box's seeds, decides.
bool NearBase(const SurfaceGraph& g, const BoxMembership& m, int k, int t,
              const OwnershipOptions& o) {
  if (!m.has_base[k] || o.base_clear_m <= 0) return false;
  return g.centroid[t].dot(m.base_up[k]) - m.base_height[k] < static_cast<float>(o.base_clear_m);
}

// Whether a triangle inside box k may seed it, by OwnershipOptions::segment_*: not where its
// segment lies mostly outside every box and is a small part of what box k holds (never for a
// thin box).
class SegmentSeedRule {
 public:
  SegmentSeedRule(const SurfaceGraph& g, const std::vector<OrientedBox>& boxes,
                  const BoxMembership& m, const OwnershipOptions& o,
                  const std::vector<int32_t>* segments)
      : segments_(o.segment_inside_fraction > 0 ? segments : nullptr),
        o_(o),
        inside_(boxes.size()),
        held_(boxes.size(), 0.0),
        thin_(boxes.size(), 0) {
    if (!segments_) return;
    for (size_t k = 0; k < boxes.size(); ++k) {
      const int up = UpAxis(boxes[k]);
      thin_[k] = boxes[k].dimensions[(up + 1) % 3] < o.segment_min_box_m &&
                 boxes[k].dimensions[(up + 2) % 3] < o.segment_min_box_m;
    }
    SL_CHECK(static_cast<int>(segments_->size()) == g.size());
    for (int t = 0; t < g.size(); ++t) {
      const int s = (*segments_)[t];
      if (s < 0) continue;
      if (m.box_count[t] == 0) {  // in no box (FindMembership counted them)
        free_[s] += g.area[t];
        continue;
      }
      const Eigen::Vector3d c = g.centroid[t].cast<double>();
      for (const int k : m.in_reach[t]) {
        if (!boxes[k].Contains(c)) continue;
        inside_[k][s] += g.area[t];
        held_[k] += g.area[t];
      }
    }
  }

  bool MaySeed(int t, int k) const {
    if (!segments_ || thin_[k]) return true;
    const int s = (*segments_)[t];
    if (s < 0) return true;
    const auto in = inside_[k].find(s);
    const double inside = in == inside_[k].end() ? 0.0 : in->second;
    if (inside >= o_.segment_share * held_[k]) return true;
    const auto out = free_.find(s);
    const double free = out == free_.end() ? 0.0 : out->second;
    return inside >= o_.segment_inside_fraction * (inside + free);
  }

 private:
  const std::vector<int32_t>* segments_;
  const OwnershipOptions& o_;
  std::vector<std::unordered_map<int, double>> inside_;  // per box: segment -> area inside it
  std::vector<double> held_;                             // per box: segmented area inside it
  std::unordered_map<int, double> free_;                 // segment -> area inside no box
  std::vector<char> thin_;  // per box: narrower than segment_min_box_m, so no rule
};

class OwnerFlood {
 public:
  OwnerFlood(const SurfaceGraph& graph, const std::vector<int32_t>& support,
             const BoxMembership& membership, const OwnershipOptions& options)
      : g_(graph),
        m_(membership),
        o_(options),
        owner_(graph.size(), kBackground),
        done_(graph.size(), 0),
        support_(graph.size(), 0),
        background_factor_(static_cast<float>(options.background_factor)) {
    for (int t = 0; t < graph.size(); ++t) support_[t] = support[t] >= 0;
  }

  void Seed(int t, int label) { queue_.push({0.0f, t, label}); }
  bool Reached(int t) const { return done_[t] != 0; }

  std::vector<int32_t> Run() {
    while (!queue_.empty()) {
      const Item item = queue_.top();
      queue_.pop();
      if (done_[item.triangle]) continue;
      done_[item.triangle] = 1;
      owner_[item.triangle] = item.label;
      for (const int32_t* n = g_.begin(item.triangle); n != g_.end(item.triangle); ++n) {
        if (done_[*n] || !MayOwn(*n, item.label)) continue;
        float step = StepCost(item.triangle, *n);
        if (item.label == kBackground && !support_[*n]) step *= background_factor_;
        queue_.push({item.cost + step, *n, item.label});
      }
    }
    return owner_;
  }

 private:
  struct Item {
    float cost;
    int triangle;
    int label;
    bool operator>(const Item& o) const {
      if (cost != o.cost) return cost > o.cost;
      return triangle != o.triangle ? triangle > o.triangle : label > o.label;
    }
  };

  bool MayOwn(int t, int label) const {
    if (label == kBackground) return true;
    const std::vector<int>& r = m_.in_reach[t];
    return HasBox(r, label);
  }

  float StepCost(int a, int b) const {
    const float length = (g_.centroid[a] - g_.centroid[b]).norm();
    const float bend = std::max(0.0f, 1.0f - g_.normal[a].dot(g_.normal[b]));
    const double weight = IsConcave(g_, a, b) ? o_.concave_weight : o_.convex_weight;
    float factor = 1.0f + static_cast<float>(weight) * bend;
    if (!g_.color.empty())
      factor += static_cast<float>(o_.colour_weight) * (g_.color[a] - g_.color[b]).norm();
    return length * factor;
  }

  const SurfaceGraph& g_;
  const BoxMembership& m_;
  const OwnershipOptions& o_;
  std::vector<int32_t> owner_;
  std::vector<char> done_;
  std::vector<char> support_;
  float background_factor_;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> queue_;
};

}  // namespace

void OwnershipOptions::Validate() const {
  if (!(reach_fraction >= 0 && reach_fraction <= 1))
    throw OptionError("reach_fraction", "a fraction in 0..1");
  if (!(reach_min_m >= 0 && reach_min_m <= 1)) throw OptionError("reach_min_m", "metres in 0..1");
  if (!(reach_max_m >= reach_min_m && reach_max_m <= 1))
    throw OptionError("reach_max_m", "metres in [the least reach, 1]");
  for (const auto& [name, w] :
       {std::pair{"concave_weight", concave_weight}, std::pair{"convex_weight", convex_weight},
        std::pair{"colour_weight", colour_weight}})
    if (!(w >= 0 && w <= 1000)) throw OptionError(name, "a weight in 0..1000");
  if (!(background_factor >= 1 && background_factor <= 100))
    throw OptionError("background_factor", "a factor in 1..100");
  if (!(reach_yaw_deg >= 0 && reach_yaw_deg <= 45))
    throw OptionError("reach_yaw_deg", "degrees in 0..45");
  if (!(nested_fraction >= 0 && nested_fraction <= 1))
    throw OptionError("nested_fraction", "a fraction in 0..1");
  for (const auto& [name, f] : {std::pair{"base_outside_fraction", base_outside_fraction},
                                std::pair{"base_band_fraction", base_band_fraction}})
    if (!(f >= 0 && f <= 1)) throw OptionError(name, "a fraction in 0..1");
  if (!(base_band_max_m >= 0 && base_band_max_m <= 0.2))
    throw OptionError("base_band_max_m", "metres in 0..0.2");
  if (!(base_normal_deg >= 0 && base_normal_deg <= 60))
    throw OptionError("base_normal_deg", "degrees in 0..60");
  if (!(base_inlier_m > 0 && base_inlier_m <= 0.05))
    throw OptionError("base_inlier_m", "metres in (0, 0.05]");
  if (!(base_min_area_m2 >= 0 && base_min_area_m2 <= 10))
    throw OptionError("base_min_area_m2", "square metres in 0..10");
  if (!(base_clear_m >= 0 && base_clear_m <= 0.2))
    throw OptionError("base_clear_m", "metres in 0..0.2");
  if (!(base_below_m >= 0 && base_below_m <= 0.2))
    throw OptionError("base_below_m", "metres in 0..0.2");
  if (!(base_object_height_m >= 0 && base_object_height_m <= 1))
    throw OptionError("base_object_height_m", "metres in 0..1");
  if (!(segment_inside_fraction >= 0 && segment_inside_fraction <= 1))
    throw OptionError("segment_inside_fraction", "a fraction in 0..1");
  if (!(segment_share >= 0 && segment_share <= 1))
    throw OptionError("segment_share", "a fraction in 0..1");
  if (!(segment_level >= 0 && segment_level <= 100))
    throw OptionError("segment_level", "a merge level in 0..100");
  if (!(segment_min_box_m >= 0 && segment_min_box_m <= 1))
    throw OptionError("segment_min_box_m", "metres in 0..1");
}

OrientedBox BoxReach(const OrientedBox& box, const OwnershipOptions& options) {
  const int up = UpAxis(box);
  const double sin_yaw = std::sin(options.reach_yaw_deg * M_PI / 180.0);
  OrientedBox reach = box;
  for (int a = 0; a < 3; ++a) {
    double side = options.reach_fraction * box.dimensions[a];
    if (a != up) side += sin_yaw * box.dimensions[3 - a - up] / 2;  // the ends of a turned box
    reach.dimensions[a] += 2 * std::clamp(side, options.reach_min_m, options.reach_max_m);
  }
  return reach;
}

std::vector<int32_t> OwnSurfaces(const SurfaceGraph& graph, const std::vector<int32_t>& support,
                                 const std::vector<OrientedBox>& boxes,
                                 const OwnershipOptions& options,
                                 const std::vector<int32_t>* segments) {
  options.Validate();
  SL_CHECK(static_cast<int>(support.size()) == graph.size());
  BoxMembership membership = FindMembership(graph, boxes, options);
  ExcludeBases(graph, support, boxes, options, &membership);
  const std::vector<char> nested = NestedBoxes(graph, support, membership, boxes.size(), options);
  const SegmentSeedRule segment_rule(graph, boxes, membership, options, segments);
  OwnerFlood flood(graph, support, membership, options);
  for (int t = 0; t < graph.size(); ++t) {
    const int k = membership.smallest_box[t];
    if (support[t] >= 0 || membership.in_reach[t].empty())
      flood.Seed(t, kBackground);
    else if (k >= 0 &&
             (Exclusive(membership, t) ||
              (nested[k] && !NearBase(graph, membership, k, t, options))) &&
             segment_rule.MaySeed(t, k))
      flood.Seed(t, k);
  }
  std::vector<int32_t> owner = flood.Run();
  // What no seed reaches (a part wholly in overlaps) seeds the smallest box holding it.
  bool unreached = false;
  for (int t = 0; t < graph.size(); ++t) {
    if (flood.Reached(t) || membership.smallest_box[t] < 0) continue;
    flood.Seed(t, membership.smallest_box[t]);
    unreached = true;
  }
  return unreached ? flood.Run() : owner;
}

}  // namespace scenelabel

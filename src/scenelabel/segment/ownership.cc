#include "scenelabel/segment/ownership.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <queue>

#include "scenelabel/util/error.h"

namespace scenelabel {
namespace {

constexpr int kBackground = -1;

// Per triangle: the boxes whose reach and whose box hold its centroid.
struct BoxMembership {
  std::vector<std::vector<int>> in_reach;  // per triangle, box indices
  std::vector<int> box_count;              // how many boxes hold it
  std::vector<int> smallest_box;           // the smallest box holding it, -1 when none
};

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
    for (int k = 0; k < static_cast<int>(boxes.size()); ++k) {
      if (!bounds[k].contains(c) || !reach[k].Contains(c)) continue;
      m.in_reach[t].push_back(k);
      if (boxes[k].Contains(c)) {
        ++m.box_count[t];
        const int s = m.smallest_box[t];
        if (s < 0 || boxes[k].Volume() < boxes[s].Volume()) m.smallest_box[t] = k;
      }
    }
  });
  return m;
}

// Inside one box and within no other box's reach: surely that box's, unless it is support.
bool Exclusive(const BoxMembership& m, int t) {
  return m.box_count[t] == 1 && m.in_reach[t].size() == 1;
}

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
    return std::find(r.begin(), r.end(), label) != r.end();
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
}

OrientedBox BoxReach(const OrientedBox& box, const OwnershipOptions& options) {
  // The box axis nearest the world's up (+y) is the one a yaw turns about.
  const Eigen::Matrix3d r = box.rotation.toRotationMatrix();
  int up = 0;
  r.row(1).cwiseAbs().maxCoeff(&up);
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
                                 const OwnershipOptions& options) {
  options.Validate();
  SL_CHECK(static_cast<int>(support.size()) == graph.size());
  const BoxMembership membership = FindMembership(graph, boxes, options);
  const std::vector<char> nested = NestedBoxes(graph, support, membership, boxes.size(), options);
  OwnerFlood flood(graph, support, membership, options);
  for (int t = 0; t < graph.size(); ++t) {
    const int k = membership.smallest_box[t];
    if (support[t] >= 0 || membership.in_reach[t].empty())
      flood.Seed(t, kBackground);
    else if (k >= 0 && (Exclusive(membership, t) || nested[k]))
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

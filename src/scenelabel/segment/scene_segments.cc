#include "scenelabel/segment/scene_segments.h"

#include <algorithm>
#include <cmath>
#include <queue>
#include <unordered_map>

#include "scenelabel/geometry/point_grid.h"
#include "scenelabel/util/error.h"

namespace scenelabel {
namespace {

struct BoundaryStats {
  double sum = 0;  // of the edges' dissimilarities
  int count = 0;
  void Add(const BoundaryStats& o) {
    sum += o.sum;
    count += o.count;
  }
};

struct Candidate {
  float cost;
  int32_t slot_a, slot_b, node_a, node_b;
  bool operator>(const Candidate& o) const { return cost > o.cost; }
};

// Bottom-up merging. Each live segment keeps the slot of one of its triangles; a merge keeps the
// slot with more neighbours, so only the smaller side's neighbours are renamed. Candidates in the
// queue go stale when a side merges; a stale one popped is re-priced and queued again (a merged
// pair's cost is never below the cheaper of its parts' stale entries, so the order stays exact).
class Agglomerator {
 public:
  Agglomerator(const SurfaceGraph& graph, const SceneSegmentOptions& options, SceneSegments* out)
      : g_(graph), o_(options), out_(out) {
    const int n = graph.size();
    out_->nodes.assign(n, SegmentNode{});
    out_->nodes.reserve(2 * static_cast<size_t>(n));
    for (int t = 0; t < n; ++t) out_->nodes[t].area = graph.area[t];
    node_of_slot_.resize(n);
    for (int t = 0; t < n; ++t) node_of_slot_[t] = t;
    adjacent_.resize(n);
  }

  void Run() {
    Seed();
    while (!queue_.empty()) {
      const Candidate c = queue_.top();
      queue_.pop();
      const int na = node_of_slot_[c.slot_a], nb = node_of_slot_[c.slot_b];
      if (na < 0 || nb < 0) continue;
      if (na == c.node_a && nb == c.node_b) {
        Merge(c.slot_a, c.slot_b, c.cost);
        continue;
      }
      const auto it = adjacent_[c.slot_a].find(c.slot_b);
      if (it != adjacent_[c.slot_a].end()) Push(c.slot_a, c.slot_b, it->second);
    }
  }

 private:
  bool Segmentable(int t) const { return out_->support[t] < 0; }

  double Dissimilarity(int a, int b) const {
    const double fold = 1.0 - std::clamp<double>(g_.normal[a].dot(g_.normal[b]), -1.0, 1.0);
    double d = fold * (IsConcave(g_, a, b) ? o_.concave_weight : o_.convex_weight);
    if (!g_.color.empty()) d += o_.colour_weight * (g_.color[a] - g_.color[b]).norm();
    return d;
  }

  void Connect(int a, int b, double dissimilarity) {
    if (adjacent_[a].count(b)) return;
    const BoundaryStats s{dissimilarity, 1};
    adjacent_[a][b] = s;
    adjacent_[b][a] = s;
    Push(a, b, s);
  }

  void Seed() {
    for (int t = 0; t < g_.size(); ++t) {
      if (!Segmentable(t)) continue;
      for (const int32_t* n = g_.begin(t); n != g_.end(t); ++n)
        if (*n > t && Segmentable(*n)) Connect(t, *n, Dissimilarity(t, *n));
    }
    BridgeGaps();
  }

  // Connected pieces of the surface, over the graph's edges (support left out).
  std::vector<int> Components() const {
    std::vector<int> component(g_.size(), -1), stack;
    int count = 0;
    for (int seed = 0; seed < g_.size(); ++seed) {
      if (component[seed] >= 0 || !Segmentable(seed)) continue;
      component[seed] = count;
      stack.push_back(seed);
      while (!stack.empty()) {
        const int t = stack.back();
        stack.pop_back();
        for (const int32_t* n = g_.begin(t); n != g_.end(t); ++n) {
          if (component[*n] >= 0 || !Segmentable(*n)) continue;
          component[*n] = count;
          stack.push_back(*n);
        }
      }
      ++count;
    }
    return component;
  }

  // Pieces the fusion left apart (a bottle's thin neck, a stool's leg) but within gap_m of each
  // other are neighbours too, at gap_cost: each triangle links to the nearest triangle of every
  // other piece near it.
  void BridgeGaps() {
    if (o_.gap_m <= 0) return;
    const std::vector<int> component = Components();
    PointGrid grid(o_.gap_m);
    for (int t = 0; t < g_.size(); ++t)
      if (component[t] >= 0) grid.Add(g_.centroid[t], t);
    const float max_d2 = static_cast<float>(o_.gap_m * o_.gap_m);
    std::unordered_map<int, std::pair<float, int>> nearest;  // component -> (d^2, triangle)
    for (int t = 0; t < g_.size(); ++t) {
      if (component[t] < 0) continue;
      nearest.clear();
      grid.ForEachNear(g_.centroid[t], [&](int n) {
        if (component[n] <= component[t]) return;
        const float d2 = (g_.centroid[n] - g_.centroid[t]).squaredNorm();
        if (d2 > max_d2) return;
        auto it = nearest.find(component[n]);
        if (it == nearest.end() || d2 < it->second.first) nearest[component[n]] = {d2, n};
      });
      for (const auto& [piece, best] : nearest) Connect(t, best.second, o_.gap_cost);
    }
  }

  void Push(int slot_a, int slot_b, const BoundaryStats& s) {
    const SegmentNode& a = out_->nodes[node_of_slot_[slot_a]];
    const SegmentNode& b = out_->nodes[node_of_slot_[slot_b]];
    const double smaller = std::min(a.area, b.area);
    const double factor = std::min(1.0, std::sqrt(smaller / o_.small_area_m2));
    queue_.push({static_cast<float>(s.sum / s.count * factor), slot_a, slot_b,
                 node_of_slot_[slot_a], node_of_slot_[slot_b]});
  }

  void Merge(int slot_a, int slot_b, float cost) {
    const bool a_bigger = adjacent_[slot_a].size() >= adjacent_[slot_b].size();
    const int keep = a_bigger ? slot_a : slot_b, gone = a_bigger ? slot_b : slot_a;
    const int merged = static_cast<int>(out_->nodes.size());
    SegmentNode node;
    node.first_child = node_of_slot_[slot_a];
    node.second_child = node_of_slot_[slot_b];
    const SegmentNode &a = out_->nodes[node.first_child], &b = out_->nodes[node.second_child];
    node.level = std::max({cost, a.level, b.level});
    node.area = a.area + b.area;
    out_->nodes[node.first_child].parent = merged;
    out_->nodes[node.second_child].parent = merged;
    out_->nodes.push_back(node);
    node_of_slot_[keep] = merged;
    node_of_slot_[gone] = -1;

    auto& kept = adjacent_[keep];
    kept.erase(gone);
    for (const auto& [other, stats] : adjacent_[gone]) {
      if (other == keep) continue;
      kept[other].Add(stats);
      auto& theirs = adjacent_[other];
      theirs.erase(gone);
      theirs[keep].Add(stats);
    }
    for (const auto& [other, stats] : adjacent_[gone])
      if (other != keep) Push(keep, other, kept[other]);
    std::unordered_map<int32_t, BoundaryStats>().swap(adjacent_[gone]);
  }

  const SurfaceGraph& g_;
  const SceneSegmentOptions& o_;
  SceneSegments* out_;
  std::vector<int32_t> node_of_slot_;
  std::vector<std::unordered_map<int32_t, BoundaryStats>> adjacent_;
  std::priority_queue<Candidate, std::vector<Candidate>, std::greater<>> queue_;
};

}  // namespace

void SceneSegmentOptions::Validate() const {
  if (!(support_min_area_m2 >= 0 && support_min_area_m2 <= 100))
    throw OptionError("support_min_area_m2", "m^2 in 0..100");
  if (!(support_min_fraction >= 0 && support_min_fraction <= 1))
    throw OptionError("support_min_fraction", "a fraction in 0..1");
  if (!(support_min_small_m2 >= 0 && support_min_small_m2 <= 100))
    throw OptionError("support_min_small_m2", "m^2 in 0..100");
  if (!(concave_weight >= 0 && concave_weight <= 1000))
    throw OptionError("concave_weight", "a weight in 0..1000");
  if (!(convex_weight >= 0 && convex_weight <= 1000))
    throw OptionError("convex_weight", "a weight in 0..1000");
  if (!(colour_weight >= 0 && colour_weight <= 1000))
    throw OptionError("colour_weight", "a weight in 0..1000");
  if (!(gap_m >= 0 && gap_m <= 0.5)) throw OptionError("gap_m", "metres in 0..0.5");
  if (!(gap_cost >= 0 && gap_cost <= 1000)) throw OptionError("gap_cost", "a cost in 0..1000");
  if (!(small_area_m2 > 0 && small_area_m2 <= 10))
    throw OptionError("small_area_m2", "m^2 in (0, 10]");
}

int SceneSegments::NodeAt(int triangle, double level) const {
  if (triangle < 0 || triangle >= static_cast<int>(support.size()) || support[triangle] >= 0)
    return -1;
  int n = triangle;
  while (nodes[n].parent >= 0 && nodes[nodes[n].parent].level <= level) n = nodes[n].parent;
  return n;
}

std::vector<int32_t> SceneSegments::NodesAt(double level) const {
  // A parent comes after its children, so from the last node down each node's answer is its
  // parent's, or itself where the parent merged above the level.
  std::vector<int32_t> at(nodes.size());
  for (int n = static_cast<int>(nodes.size()) - 1; n >= 0; --n) {
    const int p = nodes[n].parent;
    at[n] = p >= 0 && nodes[p].level <= level ? at[p] : n;
  }
  at.resize(support.size());
  for (size_t t = 0; t < support.size(); ++t)
    if (support[t] >= 0) at[t] = -1;
  return at;
}

std::vector<int> SceneSegments::Ancestors(int triangle) const {
  std::vector<int> chain;
  if (triangle < 0 || triangle >= static_cast<int>(support.size())) return chain;
  for (int n = triangle; n >= 0; n = nodes[n].parent) chain.push_back(n);
  return chain;
}

std::vector<int> SceneSegments::Triangles(int node) const {
  std::vector<int> out, stack = {node};
  while (!stack.empty()) {
    const int n = stack.back();
    stack.pop_back();
    if (nodes[n].first_child < 0) {
      out.push_back(n);
      continue;
    }
    stack.push_back(nodes[n].first_child);
    stack.push_back(nodes[n].second_child);
  }
  return out;
}

SceneSegments SegmentScene(const SurfaceGraph& graph, const SceneSegmentOptions& options) {
  options.Validate();
  SupportSurfaceOptions support_options;
  double total_area = 0.0;
  for (int t = 0; t < graph.size(); ++t) total_area += graph.area[t];
  support_options.min_area_m2 =
      std::min(options.support_min_area_m2,
               std::max(options.support_min_small_m2, options.support_min_fraction * total_area));
  SupportSurfaces support = FindSupportSurfaces(graph, {}, support_options);
  SceneSegments out;
  out.support = std::move(support.surface);
  out.planes = std::move(support.planes);
  Agglomerator(graph, options, &out).Run();
  return out;
}

}  // namespace scenelabel

#include "scenelabel/segment/proposals.h"

#include <algorithm>
#include <cmath>

#include "scenelabel/util/error.h"

namespace scenelabel {
namespace {

using Polygon = std::vector<Eigen::Vector2d>;

// Twice the signed area (counter-clockwise positive).
double SignedArea2(const Polygon& p) {
  double a = 0;
  for (size_t i = 0; i < p.size(); ++i) {
    const Eigen::Vector2d& u = p[i];
    const Eigen::Vector2d& v = p[(i + 1) % p.size()];
    a += u.x() * v.y() - v.x() * u.y();
  }
  return a;
}

// Clips convex `subject` by convex counter-clockwise `clip` (Sutherland-Hodgman).
Polygon ClipConvex(Polygon subject, const Polygon& clip) {
  for (size_t e = 0; e < clip.size() && !subject.empty(); ++e) {
    const Eigen::Vector2d& a = clip[e];
    const Eigen::Vector2d& b = clip[(e + 1) % clip.size()];
    auto inside = [&](const Eigen::Vector2d& p) {
      return (b.x() - a.x()) * (p.y() - a.y()) - (b.y() - a.y()) * (p.x() - a.x()) >= 0;
    };
    Polygon out;
    for (size_t i = 0; i < subject.size(); ++i) {
      const Eigen::Vector2d p = subject[i], q = subject[(i + 1) % subject.size()];
      const bool p_in = inside(p), q_in = inside(q);
      if (p_in) out.push_back(p);
      if (p_in != q_in) {
        const Eigen::Vector2d d = q - p, edge = b - a;
        const double denom = edge.x() * d.y() - edge.y() * d.x();
        if (std::abs(denom) > 1e-15) {
          const double t = (edge.y() * (p.x() - a.x()) - edge.x() * (p.y() - a.y())) / denom;
          out.push_back(p + t * d);
        }
      }
    }
    subject = std::move(out);
  }
  return subject;
}

struct Upright {
  Polygon footprint;  // counter-clockwise
  double low = 0, high = 0;
};

std::optional<Upright> AsUpright(const OrientedBox& box, const Eigen::Vector3d& up) {
  if (std::abs((box.rotation * Eigen::Vector3d::UnitY()).dot(up)) < 0.999) return std::nullopt;
  const Eigen::Vector3d gx = up.unitOrthogonal(), gz = gx.cross(up);
  Upright u;
  const double h = up.dot(box.center);
  u.low = h - box.dimensions.y() / 2;
  u.high = h + box.dimensions.y() / 2;
  const Eigen::Vector3d ax = box.rotation * Eigen::Vector3d::UnitX() * (box.dimensions.x() / 2);
  const Eigen::Vector3d az = box.rotation * Eigen::Vector3d::UnitZ() * (box.dimensions.z() / 2);
  for (const auto& [sx, sz] : {std::pair{-1, -1}, {1, -1}, {1, 1}, {-1, 1}}) {
    const Eigen::Vector3d c = box.center + sx * ax + sz * az;
    u.footprint.emplace_back(gx.dot(c), gz.dot(c));
  }
  if (SignedArea2(u.footprint) < 0) std::reverse(u.footprint.begin(), u.footprint.end());
  return u;
}

// The volume two upright boxes share.
double SharedVolume(const OrientedBox& a, const OrientedBox& b, const Eigen::Vector3d& up) {
  const auto ua = AsUpright(a, up), ub = AsUpright(b, up);
  if (!ua || !ub) return 0.0;
  const double height = std::min(ua->high, ub->high) - std::max(ua->low, ub->low);
  if (height <= 0) return 0.0;
  const Polygon shared = ClipConvex(ua->footprint, ub->footprint);
  return shared.size() < 3 ? 0.0 : std::abs(SignedArea2(shared)) / 2 * height;
}

// Every segment at the levels asked for, once, that is large enough.
std::vector<int> CandidateNodes(const SceneSegments& segments, const ProposalOptions& o) {
  std::vector<char> seen(segments.nodes.size(), 0);
  std::vector<int> out;
  for (const double level : o.levels)
    for (int t = 0; t < static_cast<int>(segments.support.size()); ++t) {
      const int node = segments.NodeAt(t, level);
      if (node < 0 || seen[node]) continue;
      seen[node] = 1;
      if (segments.nodes[node].area >= o.min_area_m2) out.push_back(node);
    }
  return out;
}

// How many of `outer`'s four sides and its top `inner`'s box reaches, within `margin`.
int FacesReached(const OrientedBox& inner, const OrientedBox& outer, double margin) {
  const Eigen::Quaterniond to_outer = outer.rotation.conjugate();
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e18), hi = -lo;
  for (const Eigen::Vector3d& corner : inner.Corners()) {
    const Eigen::Vector3d q = to_outer * (corner - outer.center);
    lo = lo.cwiseMin(q);
    hi = hi.cwiseMax(q);
  }
  const Eigen::Vector3d half = outer.dimensions / 2 - Eigen::Vector3d::Constant(margin);
  return (hi.x() > half.x()) + (lo.x() < -half.x()) + (hi.z() > half.z()) + (lo.z() < -half.z()) +
         (hi.y() > half.y());
}

}  // namespace

std::vector<Proposal> SuppressOverlaps(std::vector<Proposal> all, const Eigen::Vector3d& up,
                                       const ProposalOptions& o) {
  auto best_first = [](const Proposal& a, const Proposal& b) { return a.score > b.score; };
  std::stable_sort(all.begin(), all.end(), best_first);
  std::vector<Proposal> kept;
  for (const Proposal& p : all) {
    int overlaps = 0, held = -1;
    for (size_t i = 0; i < kept.size(); ++i) {
      const Proposal& k = kept[i];
      const double shared = SharedVolume(p.box, k.box, up);
      const double smaller = std::min(p.box.Volume(), k.box.Volume());
      const double iou = shared / (p.box.Volume() + k.box.Volume() - shared);
      if (iou <= o.max_iou && shared <= o.max_inside_fraction * smaller) continue;
      ++overlaps;
      if (k.box.Volume() < p.box.Volume() && shared > o.max_inside_fraction * k.box.Volume())
        held = static_cast<int>(i);
    }
    if (overlaps == 0) {
      kept.push_back(p);
    } else if (overlaps == 1 && held >= 0 && o.part_min_score_ratio > 0 &&
               p.score >= o.part_min_score_ratio * kept[held].score &&
               FacesReached(kept[held].box, p.box, o.part_face_margin_m) >= o.part_min_faces) {
      kept[held] = p;  // the whole object over its part
    }
  }
  std::stable_sort(kept.begin(), kept.end(), best_first);  // a replaced part's slot moved
  return kept;
}

namespace {

// The up-facing triangles of the scene that are not support, where an object can stand.
std::vector<int> LedgeTriangles(const SurfaceGraph& graph, const SceneSegments& segments,
                                const Eigen::Vector3d& up, const SegmentFitOptions& fit) {
  const double cos_max = std::cos(fit.support_normal_deg * M_PI / 180.0);
  std::vector<int> out;
  for (int t = 0; t < graph.size(); ++t)
    if (segments.support[t] < 0 && graph.normal[t].cast<double>().dot(up) >= cos_max)
      out.push_back(t);
  return out;
}

// Whether the candidate `node` (boxed as `box`) stands on a ledge of another segment; if so, its
// box reaches down to the ledge's median height.
bool StandOnLedge(const SurfaceGraph& graph, const SceneSegments& segments, int node,
                  const std::vector<int>& ledges, const Eigen::Vector3d& up,
                  const ProposalOptions& o, OrientedBox* box) {
  if (o.ledge_margin_m <= 0) return false;
  const Eigen::Quaterniond inverse = box->rotation.conjugate();
  const double half_x = box->dimensions.x() / 2 + o.ledge_margin_m;
  const double half_z = box->dimensions.z() / 2 + o.ledge_margin_m;
  const double bottom = up.dot(box->center) - box->dimensions.y() / 2;
  std::vector<std::pair<double, double>> found;  // height, area
  double area = 0;
  for (const int t : ledges) {
    const Eigen::Vector3d p = graph.centroid[t].cast<double>();
    const double h = up.dot(p);
    if (h < bottom - o.fit.base_gap_m || h > bottom + 0.01) continue;
    const Eigen::Vector3d local = inverse * (p - box->center);
    if (std::abs(local.x()) > half_x || std::abs(local.z()) > half_z) continue;
    if (segments.NodeAt(t, segments.nodes[node].level) == node) continue;  // its own surface
    found.emplace_back(h, graph.area[t]);
    area += graph.area[t];
  }
  if (found.empty() || area < o.ledge_min_cover * box->dimensions.x() * box->dimensions.z())
    return false;
  std::sort(found.begin(), found.end());
  double below = 0;
  double height = found.front().first;
  for (const auto& [h, a] : found)
    if ((below += a) >= area / 2) {
      height = h;
      break;
    }
  if (height < bottom) {
    box->dimensions.y() += bottom - height;
    box->center -= up * ((bottom - height) / 2);
  }
  return true;
}

// Each proposal's segment boxed again as the fit boxes it by default (the yaw of its side
// faces), standing on the same support or ledge; a box that no longer stands is kept as it was.
void BoxWithSideYaw(const SurfaceGraph& graph, const SceneSegments& segments,
                    const Eigen::Vector3d& up, const std::vector<int>& ledges,
                    const ProposalOptions& options, std::vector<Proposal>* proposals) {
  SegmentFitOptions side = options.fit;
  side.side_yaw_min_agreement = SegmentFitOptions{}.side_yaw_min_agreement;
  for (Proposal& p : *proposals) {
    SegmentFit fit = FitNode(graph, segments, p.node, up, side);
    if (fit.on_support || StandOnLedge(graph, segments, p.node, ledges, up, options, &fit.box))
      p.box = fit.box;
  }
}

}  // namespace

void ProposalOptions::Validate() const {
  if (levels.empty()) throw OptionError("levels", "at least one merge level");
  for (double l : levels)
    if (!(l >= 0 && l <= 1000)) throw OptionError("levels", "levels in 0..1000");
  if (!(min_area_m2 >= 0 && min_area_m2 <= 100)) throw OptionError("min_area_m2", "m^2 in 0..100");
  if (!(min_size_m >= 0 && min_size_m < max_size_m))
    throw OptionError("min_size_m", "metres in [0, max_size_m)");
  if (!(max_size_m > 0 && max_size_m <= 100)) throw OptionError("max_size_m", "metres in (0, 100]");
  if (!(max_iou >= 0 && max_iou <= 1)) throw OptionError("max_iou", "a fraction in 0..1");
  if (!(max_inside_fraction >= 0 && max_inside_fraction <= 1))
    throw OptionError("max_inside_fraction", "a fraction in 0..1");
  if (!(min_score >= 0 && min_score <= 1)) throw OptionError("min_score", "a score in 0..1");
  if (!(ledge_margin_m >= 0 && ledge_margin_m <= 1))
    throw OptionError("ledge_margin_m", "metres in 0..1");
  if (!(part_min_score_ratio >= 0 && part_min_score_ratio <= 1))
    throw OptionError("part_min_score_ratio", "a fraction in 0..1");
  if (part_min_faces < 0 || part_min_faces > 5) throw OptionError("part_min_faces", "0..5 faces");
  if (!(part_face_margin_m >= 0 && part_face_margin_m <= 1))
    throw OptionError("part_face_margin_m", "metres in 0..1");
  if (!(ledge_min_score >= 0 && ledge_min_score <= 1))
    throw OptionError("ledge_min_score", "a score in 0..1");
  if (!(ledge_min_cover >= 0 && ledge_min_cover <= 10))
    throw OptionError("ledge_min_cover", "a fraction in 0..10");
  fit.Validate();
}

std::vector<Proposal> ProposeObjects(const SurfaceGraph& graph, const SceneSegments& segments,
                                     const Eigen::Vector3d& up,
                                     const std::vector<Eigen::Vector3d>& class_sizes,
                                     const ProposalOptions& options) {
  options.Validate();
  std::vector<Proposal> all;
  const std::vector<int> ledges = LedgeTriangles(graph, segments, up, options.fit);
  for (const int node : CandidateNodes(segments, options)) {
    SegmentFit fit = FitNode(graph, segments, node, up, options.fit);
    const double largest = fit.box.dimensions.maxCoeff();
    if (largest < options.min_size_m || largest > options.max_size_m) continue;
    const bool on_ledge =
        !fit.on_support && StandOnLedge(graph, segments, node, ledges, up, options, &fit.box);
    if (!fit.on_support && !on_ledge) continue;
    Proposal p;
    p.box = fit.box;
    p.node = node;
    double mismatch = 0;
    for (size_t c = 0; c < class_sizes.size(); ++c) {
      const double m = SizeMismatch(fit.box.dimensions, class_sizes[c]);
      if (p.class_index < 0 || m < mismatch) {
        p.class_index = static_cast<int>(c);
        mismatch = m;
      }
    }
    p.score = std::exp(-(mismatch + options.fit.level_weight * segments.nodes[node].level));
    if (p.score >= (on_ledge ? options.ledge_min_score : options.min_score)) all.push_back(p);
  }
  std::vector<Proposal> kept = SuppressOverlaps(std::move(all), up, options);
  if (options.box_with_side_yaw) BoxWithSideYaw(graph, segments, up, ledges, options, &kept);
  return kept;
}

double UprightBoxIou(const OrientedBox& a, const OrientedBox& b, const Eigen::Vector3d& up) {
  const double shared = SharedVolume(a, b, up);
  const double uni = a.Volume() + b.Volume() - shared;
  return uni > 0 ? shared / uni : 0.0;
}

}  // namespace scenelabel

#include "scenelabel/studio/box_tools.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <mutex>
#include <opencv2/imgproc.hpp>
#include <queue>

#include "scenelabel/geometry/point_grid.h"
#include "scenelabel/render/ray_caster.h"
#include "scenelabel/util/error.h"

namespace scenelabel {

struct ScenePicker::Impl {
  RayCaster caster;
  std::once_flag segmented;
  SurfaceGraph graph;
  SceneSegments segments;
};

ScenePicker::ScenePicker(Mesh mesh) : impl_(std::make_unique<Impl>()), mesh_(std::move(mesh)) {
  if (!mesh_.triangles.empty()) {
    impl_->caster.AddMesh(mesh_);
    impl_->caster.Commit();
  }
  vertex_offsets_.assign(mesh_.vertices.size() + 1, 0);
  for (const Eigen::Vector3i& t : mesh_.triangles)
    for (int c = 0; c < 3; ++c) ++vertex_offsets_[t[c] + 1];
  for (size_t v = 0; v < mesh_.vertices.size(); ++v) vertex_offsets_[v + 1] += vertex_offsets_[v];
  vertex_triangles_.resize(vertex_offsets_.back());
  std::vector<int> fill(vertex_offsets_.begin(), vertex_offsets_.end() - 1);
  for (size_t t = 0; t < mesh_.triangles.size(); ++t)
    for (int c = 0; c < 3; ++c)
      vertex_triangles_[fill[mesh_.triangles[t][c]]++] = static_cast<int>(t);
}

ScenePicker::~ScenePicker() = default;

std::optional<SurfaceHit> ScenePicker::Pick(const ViewRay& ray) const {
  if (mesh_.triangles.empty()) return std::nullopt;
  const RayHit hit = impl_->caster.Intersect(ray.origin.cast<float>(), ray.direction.cast<float>());
  if (!hit.Valid()) return std::nullopt;
  SurfaceHit out;
  out.triangle = hit.triangle;
  out.distance = hit.t;
  out.point = ray.origin + ray.direction * hit.t;
  const Eigen::Vector3i& t = mesh_.triangles[hit.triangle];
  const Eigen::Vector3d a = mesh_.vertices[t.x()].cast<double>();
  Eigen::Vector3d n =
      (mesh_.vertices[t.y()].cast<double>() - a).cross(mesh_.vertices[t.z()].cast<double>() - a);
  if (n.norm() < 1e-15) n = -ray.direction;
  n.normalize();
  if (n.dot(ray.direction) > 0) n = -n;
  out.normal = n;
  return out;
}

const SceneSegments& ScenePicker::Segments() const {
  std::call_once(impl_->segmented, [this] {
    impl_->graph = BuildSurfaceGraph(mesh_);
    impl_->segments = SegmentScene(impl_->graph);
  });
  return impl_->segments;
}

const SurfaceGraph& ScenePicker::Graph() const {
  Segments();
  return impl_->graph;
}

std::optional<SegmentFit> FitObjectAtHit(const ScenePicker& picker, const SurfaceHit& hit,
                                         const Eigen::Vector3d& up,
                                         const Eigen::Vector3d* class_size) {
  if (hit.triangle < 0 || hit.triangle >= static_cast<int>(picker.mesh().triangles.size()))
    return std::nullopt;
  return FitSegment(picker.Graph(), picker.Segments(), hit.triangle, up, class_size);
}

std::optional<SegmentFit> FitObjectAnyClassAtHit(const ScenePicker& picker, const SurfaceHit& hit,
                                                 const Eigen::Vector3d& up,
                                                 const std::vector<ClassInfo>& classes,
                                                 int* class_id) {
  if (hit.triangle < 0 || hit.triangle >= static_cast<int>(picker.mesh().triangles.size()))
    return std::nullopt;
  std::vector<Eigen::Vector3d> sizes;
  sizes.reserve(classes.size());
  for (const ClassInfo& c : classes) sizes.push_back(c.size);
  int index = -1;
  std::optional<SegmentFit> fit =
      FitSegmentAnyClass(picker.Graph(), picker.Segments(), hit.triangle, up, sizes, &index);
  if (index >= 0) *class_id = classes[index].class_id;
  return fit;
}

void ScenePicker::Neighbours(int t, std::vector<int>* out) const {
  out->clear();
  for (int c = 0; c < 3; ++c) {
    const int v = mesh_.triangles[t][c];
    for (int i = vertex_offsets_[v]; i < vertex_offsets_[v + 1]; ++i)
      if (vertex_triangles_[i] != t) out->push_back(vertex_triangles_[i]);
  }
}

OrientedBox PlaceBoxOnSurface(const SurfaceHit& hit, const Eigen::Vector3d& up,
                              bool gravity_aligned, const Eigen::Vector3d& size,
                              const Eigen::Vector3d& view_direction) {
  const Eigen::Vector3d box_up = gravity_aligned ? up.normalized() : hit.normal;
  // Box +z towards the viewer: with x = up x towards, z = x cross up points back at them.
  const Eigen::Vector3d towards_viewer = -view_direction;
  const Eigen::Vector3d x_hint = box_up.cross(towards_viewer);
  OrientedBox box;
  box.rotation = UprightRotation(box_up, x_hint.norm() > 1e-9 ? x_hint : box_up.unitOrthogonal());
  box.dimensions = size;
  box.center = hit.point + box_up * (size.y() / 2);
  return box;
}

namespace {

// One-click fit (FitBoxAtHit) as its steps: the support below the hit, region growing from the
// hit over nearby surface points, parts stacked over the footprint, the tight upright box.
class BoxFit {
 public:
  BoxFit(const Mesh& mesh, const SurfaceHit& hit, const Eigen::Vector3d& up, const FitOptions& o)
      : mesh_(mesh),
        hit_(hit),
        up_(up.normalized()),
        o_(o),
        cos_support_(std::cos(o.support_normal_deg * M_PI / 180.0)),
        gx_(up_.unitOrthogonal()),
        gz_(gx_.cross(up_)),
        grid_(o.max_edge_m) {
    normals_ = mesh.normals;
    if (!mesh.HasNormals()) {  // per-vertex normals from the triangles when the mesh has none
      Mesh copy = mesh;
      copy.ComputeVertexNormals();
      normals_ = copy.normals;
    }
  }

  std::optional<FitResult> Run() {
    FindSupport();
    if (IsSupportTriangle(hit_.triangle)) return std::nullopt;
    BuildGrid();
    GrowRegion();
    return UprightBox();
  }

 private:
  Eigen::Vector3d Point(int v) const { return mesh_.vertices[v].cast<double>(); }
  double Horizontal(const Eigen::Vector3d& p) const {
    const Eigen::Vector3d d = p - hit_.point;
    return (d - d.dot(up_) * up_).norm();
  }
  bool FacesUp(int v) const { return normals_[v].cast<double>().dot(up_) >= 0.95; }
  // Within radius_m of the hit, facing up: a vertex that could be on the support.
  bool SupportCandidate(int v) const { return Horizontal(Point(v)) <= o_.radius_m && FacesUp(v); }
  static int Bin(double h) { return static_cast<int>(std::floor(h / 0.01)); }

  // The support: the highest up-facing level below the hit holding many vertices nearby
  // (1 cm bins of height, two neighbouring bins together to be robust to a level on a bin edge).
  void FindSupport() {
    const double hit_h = up_.dot(hit_.point);
    std::map<int, int> levels;
    for (size_t v = 0; v < mesh_.vertices.size(); ++v) {
      if (!SupportCandidate(static_cast<int>(v))) continue;
      const double h = up_.dot(Point(static_cast<int>(v)));
      if (h <= hit_h + 0.01) ++levels[Bin(h)];
    }
    int best_count = 0;
    for (const auto& [bin, count] : levels) best_count = std::max(best_count, count);
    for (auto it = levels.rbegin(); it != levels.rend(); ++it) {
      const int count = it->second + (levels.count(it->first - 1) ? levels.at(it->first - 1) : 0);
      if (count < std::max(30, best_count / 5)) continue;
      result_.found_support = true;
      result_.support_height = MeanHeightOfBins(it->first - 1, it->first);
      return;
    }
  }

  double MeanHeightOfBins(int lo, int hi) const {
    double sum = 0;
    int n = 0;
    for (size_t v = 0; v < mesh_.vertices.size(); ++v) {
      const double h = up_.dot(Point(static_cast<int>(v)));
      const int b = Bin(h);
      if (b >= lo && b <= hi && SupportCandidate(static_cast<int>(v))) {
        sum += h;
        ++n;
      }
    }
    return sum / std::max(1, n);
  }

  bool IsSupportVertex(int v) const {
    if (!result_.found_support) return false;
    const double h = up_.dot(Point(v));
    if (h < result_.support_height - o_.support_tolerance_m) return true;  // below the support
    return std::abs(h - result_.support_height) <= o_.support_tolerance_m &&
           normals_[v].cast<double>().dot(up_) >= cos_support_;
  }

  bool IsSupportTriangle(int t) const {
    if (!result_.found_support) return false;
    for (int c = 0; c < 3; ++c) {
      const int v = mesh_.triangles[t][c];
      const double h = up_.dot(Point(v));
      if (h < result_.support_height - o_.support_tolerance_m) return true;
      if (std::abs(h - result_.support_height) > o_.support_tolerance_m ||
          normals_[v].cast<double>().dot(up_) < cos_support_)
        return false;
    }
    return true;
  }

  // The vertices within radius_m, hashed in cells of max_edge_m.
  void BuildGrid() {
    for (size_t v = 0; v < mesh_.vertices.size(); ++v) {
      if (Horizontal(Point(static_cast<int>(v))) > o_.radius_m) continue;
      grid_.Add(mesh_.vertices[v], static_cast<int>(v));
    }
  }

  // Region growing over vertices, to neighbours within max_edge_m in space (not only along mesh
  // edges: thin parts of a fused object, like stool legs, often come apart from the rest), never
  // into the support; then again from parts stacked over the footprint, up to 4 passes.
  void GrowRegion() {
    taken_.assign(mesh_.vertices.size(), 0);
    for (int c = 0; c < 3; ++c) {
      const int v = mesh_.triangles[hit_.triangle][c];
      if (!taken_[v] && !IsSupportVertex(v)) {
        taken_[v] = 1;
        queue_.push_back(v);
      }
    }
    for (int pass = 0; pass < 4; ++pass) {
      FloodFromQueue();
      if (region_.size() < 3 || !SeedStackedParts()) break;
    }
  }

  void FloodFromQueue() {
    const float max_d2 = static_cast<float>(o_.max_edge_m * o_.max_edge_m);
    while (!queue_.empty()) {
      const int v = queue_.back();
      queue_.pop_back();
      region_.push_back(v);
      grid_.ForEachNear(mesh_.vertices[v], [&](int n) {
        if (taken_[n] || (mesh_.vertices[n] - mesh_.vertices[v]).squaredNorm() > max_d2) return;
        taken_[n] = 1;
        if (!IsSupportVertex(n)) queue_.push_back(n);
      });
    }
  }

  // Parts of the object stacked over what was found but not touching it (a stool's seat over a
  // leg whose top the cameras never saw): seeds from vertices above or below the footprint.
  // Returns whether it found any.
  bool SeedStackedParts() {
    std::vector<cv::Point2f> footprint;
    for (int v : region_) footprint.push_back(Ground(Point(v)));
    const cv::RotatedRect r = cv::minAreaRect(footprint);
    const double ca = std::cos(r.angle * M_PI / 180), sa = std::sin(r.angle * M_PI / 180);
    const double half_w = r.size.width / 2 + 0.02, half_h = r.size.height / 2 + 0.02;
    grid_.ForEach([&](int n) {
      if (taken_[n] || IsSupportVertex(n)) return;
      const Eigen::Vector3d p = Point(n);
      const double u = gx_.dot(p) - r.center.x, w = gz_.dot(p) - r.center.y;
      if (std::abs(ca * u + sa * w) <= half_w && std::abs(-sa * u + ca * w) <= half_h) {
        taken_[n] = 1;
        queue_.push_back(n);
      }
    });
    return !queue_.empty();
  }

  cv::Point2f Ground(const Eigen::Vector3d& p) const {
    return {static_cast<float>(gx_.dot(p)), static_cast<float>(gz_.dot(p))};
  }

  // The tight upright box: the min-area rectangle in the ground plane, height from the support.
  // The footprint comes from points clear of the support: where a fused object meets its support
  // the surface bends outwards over a few centimetres, which would widen the box.
  std::optional<FitResult> UprightBox() {
    std::vector<cv::Point2f> ground, low;
    double h_min = 1e18, h_max = -1e18;
    for (int v : region_) {
      const Eigen::Vector3d p = Point(v);
      const double h = up_.dot(p);
      const bool near_support =
          result_.found_support && h < result_.support_height + o_.footprint_clearance_m;
      (near_support ? low : ground).push_back(Ground(p));
      h_min = std::min(h_min, h);
      h_max = std::max(h_max, h);
    }
    std::vector<cv::Point2f> all = ground;
    all.insert(all.end(), low.begin(), low.end());
    if (all.size() < 3) return std::nullopt;
    const cv::RotatedRect rect = Footprint(all, ground);
    const double angle = rect.angle * M_PI / 180.0;
    const Eigen::Vector3d axis_x = std::cos(angle) * gx_ + std::sin(angle) * gz_;
    const double bottom = result_.found_support ? std::min(result_.support_height, h_max) : h_min;
    result_.box.rotation = UprightRotation(up_, axis_x);
    result_.box.dimensions =
        Eigen::Vector3d(std::max(0.005f, rect.size.width), std::max(0.005, h_max - bottom),
                        std::max(0.005f, rect.size.height));
    result_.box.center = rect.center.x * gx_ + rect.center.y * gz_ + up_ * ((bottom + h_max) / 2);
    result_.vertices = region_.size();
    return result_;
  }

  // The footprint of the points clear of the support, unless the low points reach well beyond
  // it (a real base, as under a lamp), not just the bend into the support.
  cv::RotatedRect Footprint(const std::vector<cv::Point2f>& all,
                            const std::vector<cv::Point2f>& ground) const {
    const cv::RotatedRect rect = cv::minAreaRect(all);
    if (ground.size() < 30) return rect;
    const cv::RotatedRect high = cv::minAreaRect(ground);
    const float grow = 2 * static_cast<float>(o_.footprint_clearance_m);
    const float all_long = std::max(rect.size.width, rect.size.height),
                all_short = std::min(rect.size.width, rect.size.height);
    const float high_long = std::max(high.size.width, high.size.height),
                high_short = std::min(high.size.width, high.size.height);
    return all_long - high_long < grow && all_short - high_short < grow ? high : rect;
  }

  const Mesh& mesh_;
  const SurfaceHit& hit_;
  const Eigen::Vector3d up_;
  const FitOptions& o_;
  const double cos_support_;
  const Eigen::Vector3d gx_, gz_;  // the ground plane's axes
  std::vector<Eigen::Vector3f> normals_;
  FitResult result_;
  PointGrid grid_;
  std::vector<char> taken_;
  std::vector<int> region_, queue_;
};

}  // namespace

void FitOptions::Validate() const {
  if (!(radius_m > 0 && radius_m <= 10)) throw OptionError("radius_m", "metres in (0, 10]");
  if (!(support_tolerance_m > 0 && support_tolerance_m <= 0.5))
    throw OptionError("support_tolerance_m", "metres in (0, 0.5]");
  if (!(support_normal_deg > 0 && support_normal_deg < 90))
    throw OptionError("support_normal_deg", "degrees in (0, 90)");
  if (!(max_edge_m > 0 && max_edge_m <= 1)) throw OptionError("max_edge_m", "metres in (0, 1]");
  if (!(footprint_clearance_m >= 0 && footprint_clearance_m <= 1))
    throw OptionError("footprint_clearance_m", "metres in 0..1");
}

std::optional<FitResult> FitBoxAtHit(const ScenePicker& picker, const SurfaceHit& hit,
                                     const Eigen::Vector3d& up, const FitOptions& o) {
  o.Validate();
  const Mesh& mesh = picker.mesh();
  if (hit.triangle < 0 || hit.triangle >= static_cast<int>(mesh.triangles.size()))
    return std::nullopt;
  return BoxFit(mesh, hit, up, o).Run();
}

double BoxIou3d(const OrientedBox& a, const OrientedBox& b) {
  // Sample the bounds of both on a regular grid.
  Eigen::AlignedBox3d bounds = a.WorldBounds();
  bounds.extend(b.WorldBounds());
  constexpr int kSteps = 80;
  const Eigen::Vector3d step = bounds.sizes() / kSteps;
  long long in_a = 0, in_b = 0, in_both = 0;
  for (int i = 0; i < kSteps; ++i) {
    for (int j = 0; j < kSteps; ++j) {
      for (int k = 0; k < kSteps; ++k) {
        const Eigen::Vector3d p =
            bounds.min() + step.cwiseProduct(Eigen::Vector3d(i + 0.5, j + 0.5, k + 0.5));
        const bool x = a.Contains(p), y = b.Contains(p);
        in_a += x;
        in_b += y;
        in_both += x && y;
      }
    }
  }
  const long long uni = in_a + in_b - in_both;
  return uni > 0 ? double(in_both) / double(uni) : 0.0;
}

std::optional<double> RayBoxDistance(const ViewRay& ray, const OrientedBox& box) {
  const Eigen::Quaterniond inv = box.rotation.conjugate();
  const Eigen::Vector3d o = inv * (ray.origin - box.center), d = inv * ray.direction;
  const Eigen::Vector3d half = box.dimensions / 2;
  double t0 = -1e18, t1 = 1e18;
  for (int a = 0; a < 3; ++a) {
    if (std::abs(d[a]) < 1e-12) {
      if (std::abs(o[a]) > half[a]) return std::nullopt;
      continue;
    }
    double ta = (-half[a] - o[a]) / d[a], tb = (half[a] - o[a]) / d[a];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
  }
  if (t0 > t1 || t1 < 0) return std::nullopt;
  return std::max(0.0, t0);
}

}  // namespace scenelabel

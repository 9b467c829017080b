#include "scenelabel/segment/support_surfaces.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "scenelabel/util/error.h"

namespace scenelabel {
namespace {

// Area-weighted moments of a region's centroids, for its least-squares plane.
struct PlaneMoments {
  double weight = 0;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  Eigen::Matrix3d outer = Eigen::Matrix3d::Zero();
  void Add(const Eigen::Vector3d& p, double w) {
    weight += w;
    sum += w * p;
    outer += w * p * p.transpose();
  }
  Plane Fit(const Eigen::Vector3d& reference) const {
    const Eigen::Vector3d mean = sum / weight;
    return PlaneFromMoments(mean, outer / weight - mean * mean.transpose(), reference);
  }
};

// How flat the surface is around each triangle: the smallest cosine between its normal and its
// neighbours'. Flattest first is the order regions are grown from.
std::vector<int> FlattestFirst(const SurfaceGraph& g) {
  std::vector<float> flatness(g.size(), -1.0f);
  for (int t = 0; t < g.size(); ++t) {
    float lowest = 1.0f;
    for (const int32_t* n = g.begin(t); n != g.end(t); ++n)
      lowest = std::min(lowest, g.normal[t].dot(g.normal[*n]));
    flatness[t] = lowest;
  }
  std::vector<int> order(g.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](int a, int b) { return flatness[a] > flatness[b]; });
  return order;
}

class PlaneGrower {
 public:
  PlaneGrower(const SurfaceGraph& graph, const SupportSurfaceOptions& options)
      : g_(graph), o_(options), region_of_(graph.size(), -1) {}

  // Grows a region from `seed` through triangles on its plane (refitted as it doubles), then
  // absorbs loosely fitting neighbours. Returns the region's triangles and plane.
  std::vector<int> Grow(int seed, int id, Plane* plane) {
    std::vector<int> region = {seed};
    region_of_[seed] = id;
    PlaneMoments moments;
    moments.Add(g_.centroid[seed].cast<double>(), g_.area[seed]);
    plane->normal = g_.normal[seed].cast<double>();
    plane->offset = plane->normal.dot(g_.centroid[seed].cast<double>());
    size_t refit_at = 16;
    const double cos_strict = std::cos(o_.max_angle_deg * M_PI / 180.0);
    for (size_t i = 0; i < region.size(); ++i) {
      for (const int32_t* n = g_.begin(region[i]); n != g_.end(region[i]); ++n) {
        if (region_of_[*n] != -1 || !Fits(*n, *plane, cos_strict, o_.inlier_m)) continue;
        region_of_[*n] = id;
        region.push_back(*n);
        moments.Add(g_.centroid[*n].cast<double>(), g_.area[*n]);
      }
      if (region.size() >= refit_at) {
        *plane = moments.Fit(plane->normal);
        refit_at *= 2;
      }
    }
    if (region.size() >= 3) *plane = moments.Fit(plane->normal);
    Absorb(id, *plane, &region);
    return region;
  }

  // Gives a rejected region's triangles back.
  void Release(const std::vector<int>& region) {
    for (int t : region) region_of_[t] = -1;
  }

  double Area(const std::vector<int>& region) const {
    double area = 0;
    for (int t : region) area += g_.area[t];
    return area;
  }

 private:
  bool Fits(int t, const Plane& plane, double cos_max, double inlier) const {
    return std::abs(plane.normal.dot(g_.normal[t].cast<double>())) > cos_max &&
           std::abs(plane.Distance(g_.centroid[t].cast<double>())) < inlier;
  }

  void Absorb(int id, const Plane& plane, std::vector<int>* region) {
    const double cos_loose = std::cos(o_.loose_angle_deg * M_PI / 180.0);
    for (size_t i = 0; i < region->size(); ++i) {
      const int t = (*region)[i];
      for (const int32_t* n = g_.begin(t); n != g_.end(t); ++n) {
        if (region_of_[*n] != -1 || !Fits(*n, plane, cos_loose, o_.loose_inlier_m)) continue;
        region_of_[*n] = id;
        region->push_back(*n);
      }
    }
  }

  const SurfaceGraph& g_;
  const SupportSurfaceOptions& o_;
  std::vector<int> region_of_;
};

// The region's area whose centroids lie outside every box.
double AreaOutsideBoxes(const SurfaceGraph& g, const std::vector<int>& region,
                        const std::vector<OrientedBox>& boxes) {
  double area = 0;
  for (int t : region) {
    const Eigen::Vector3d c = g.centroid[t].cast<double>();
    bool inside = false;
    for (const OrientedBox& b : boxes)
      if (b.Contains(c)) {
        inside = true;
        break;
      }
    if (!inside) area += g.area[t];
  }
  return area;
}

// Triangles on an accepted plane but cut off from its region (bumps and holes in a noisy floor):
// within the loose tolerances of the plane and inside the region's bounds, they are support too.
void AdoptCoplanar(const SurfaceGraph& g, const std::vector<Eigen::AlignedBox3d>& extents,
                   const SupportSurfaceOptions& o, SupportSurfaces* out) {
  const double cos_loose = std::cos(o.loose_angle_deg * M_PI / 180.0);
  for (int t = 0; t < g.size(); ++t) {
    if (out->surface[t] >= 0) continue;
    const Eigen::Vector3d c = g.centroid[t].cast<double>();
    for (size_t i = 0; i < out->planes.size(); ++i) {
      const Plane& plane = out->planes[i];
      if (std::abs(plane.Distance(c)) < o.loose_inlier_m &&
          std::abs(plane.normal.dot(g.normal[t].cast<double>())) > cos_loose &&
          extents[i].contains(c)) {
        out->surface[t] = static_cast<int32_t>(i);
        break;
      }
    }
  }
}

}  // namespace

void SupportSurfaceOptions::Validate() const {
  if (!(max_angle_deg > 0 && max_angle_deg < 90))
    throw OptionError("max_angle_deg", "degrees in (0, 90)");
  if (!(inlier_m > 0 && inlier_m <= 0.1)) throw OptionError("inlier_m", "metres in (0, 0.1]");
  if (!(loose_angle_deg >= max_angle_deg && loose_angle_deg < 90))
    throw OptionError("loose_angle_deg", "degrees in [max_angle_deg, 90)");
  if (!(loose_inlier_m >= inlier_m && loose_inlier_m <= 0.1))
    throw OptionError("loose_inlier_m", "metres in [inlier_m, 0.1]");
  if (!(min_area_m2 >= 0 && min_area_m2 <= 100)) throw OptionError("min_area_m2", "m^2 in 0..100");
  if (!(min_outside_area_m2 >= 0 && min_outside_area_m2 <= 100))
    throw OptionError("min_outside_area_m2", "m^2 in 0..100");
  if (!(min_outside_fraction >= 0 && min_outside_fraction <= 1))
    throw OptionError("min_outside_fraction", "a fraction in 0..1");
}

SupportSurfaces FindSupportSurfaces(const SurfaceGraph& graph,
                                    const std::vector<OrientedBox>& boxes,
                                    const SupportSurfaceOptions& options) {
  options.Validate();
  SupportSurfaces out;
  out.surface.assign(graph.size(), -1);
  PlaneGrower grower(graph, options);
  std::vector<char> tried(graph.size(), 0);
  std::vector<Eigen::AlignedBox3d> extents;
  for (const int seed : FlattestFirst(graph)) {
    if (tried[seed] || out.surface[seed] != -1) continue;
    const int id = static_cast<int>(out.planes.size());
    Plane plane;
    const std::vector<int> region = grower.Grow(seed, id, &plane);
    for (int t : region) tried[t] = 1;
    const double area = grower.Area(region);
    const double outside = AreaOutsideBoxes(graph, region, boxes);
    if (area < options.min_area_m2 || outside < options.min_outside_area_m2 ||
        outside < options.min_outside_fraction * area) {
      grower.Release(region);
      continue;
    }
    Eigen::AlignedBox3d extent;
    for (int t : region) {
      out.surface[t] = id;
      extent.extend(graph.centroid[t].cast<double>());
    }
    extents.push_back(extent);
    out.planes.push_back(plane);
    out.areas.push_back(area);
  }
  AdoptCoplanar(graph, extents, options, &out);
  return out;
}

}  // namespace scenelabel

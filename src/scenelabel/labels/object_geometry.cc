#include "scenelabel/labels/object_geometry.h"

#include <tbb/parallel_for.h>
#include <tbb/parallel_pipeline.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <memory>
#include <numeric>
#include <random>

#include "scenelabel/geometry/point_grid.h"
#include "scenelabel/recon/mesh_clean.h"
#include "scenelabel/recon/scene_frames.h"
#include "scenelabel/recon/tsdf_volume.h"
#include "scenelabel/segment/surface_graph.h"
#include "scenelabel/util/error.h"

namespace scenelabel {
namespace {

// Least-squares plane through points (normal oriented like `reference`).
Plane FitPlane(const std::vector<Eigen::Vector3d>& points, const Eigen::Vector3d& reference) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : points) mean += p;
  mean /= static_cast<double>(points.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& p : points) cov += (p - mean) * (p - mean).transpose();
  return PlaneFromMoments(mean, cov, reference);
}

bool OnPlane(const Plane& plane, const Eigen::Vector3d& p, const Eigen::Vector3d& n,
             double inlier_m, double cos_max) {
  return std::abs(plane.Distance(p)) < inlier_m && std::abs(plane.normal.dot(n)) > cos_max;
}

}  // namespace

void SupportOptions::Validate() const {
  if (!(shell_m > 0 && shell_m <= 1)) throw OptionError("shell_m", "metres in (0, 1]");
  if (!(inlier_m > 0 && inlier_m <= 0.2)) throw OptionError("inlier_m", "metres in (0, 0.2]");
  if (!(max_normal_deg > 0 && max_normal_deg < 90))
    throw OptionError("max_normal_deg", "degrees in (0, 90)");
  if (!(min_shell_fraction >= 0 && min_shell_fraction <= 1))
    throw OptionError("min_shell_fraction", "a fraction in 0..1");
  if (max_planes < 0 || max_planes > 10) throw OptionError("max_planes", "an integer in 0..10");
}

void RefineOptions::Validate() const {
  if (!(voxel_size >= 0.001 && voxel_size <= 0.05))
    throw OptionError("voxel_size", "metres in 0.001..0.05");
  if (!(truncation_voxels >= 1.5 && truncation_voxels <= 20))
    throw OptionError("truncation_voxels", "voxels in 1.5..20");
  for (const auto& [name, v] : {std::pair{"behind_voxels", behind_voxels},
                                std::pair{"thin_behind_voxels", thin_behind_voxels}})
    if (!ValidBehindVoxels(v, truncation_voxels)) throw OptionError(name, kBehindVoxelsRange);
  if (!(margin_m >= 0 && margin_m <= 1)) throw OptionError("margin_m", "metres in 0..1");
  if (!(unowned_margin_m >= 0 && unowned_margin_m <= 0.1))
    throw OptionError("unowned_margin_m", "metres in 0..0.1");
  if (!(min_weight >= 1)) throw OptionError("min_weight", "a number >= 1");
  if (!(max_cells >= 1e3 && max_cells <= 1e9))
    throw OptionError("max_cells", "a number of voxel faces in 1e3..1e9");
  if (!(simplify_error_m >= 0 && simplify_error_m <= 0.01))
    throw OptionError("simplify_error_m", "metres in 0..0.01");
  if (!(owner_radius_m > 0 && owner_radius_m <= 0.2))
    throw OptionError("owner_radius_m", "metres in (0, 0.2]");
  if (!(max_depth > 0 && max_depth <= 20)) throw OptionError("max_depth", "metres in (0, 20]");
  if (confidence_threshold < 0 || confidence_threshold > 2)
    throw OptionError("confidence_threshold", "0, 1 or 2");
}

std::vector<Plane> FindSupportPlanes(const Mesh& scene, const OrientedBox& box,
                                     const SupportOptions& options) {
  SL_CHECK(scene.HasNormals());
  const Eigen::AlignedBox3d outer = box.WorldBounds(options.shell_m);
  std::vector<Eigen::Vector3d> points, normals;
  for (size_t v = 0; v < scene.vertices.size(); ++v) {
    const Eigen::Vector3d p = scene.vertices[v].cast<double>();
    if (!outer.contains(p) || !box.Contains(p, options.shell_m) || box.Contains(p)) continue;
    points.push_back(p);
    normals.push_back(scene.normals[v].cast<double>());
  }
  std::vector<Plane> planes;
  const double cos_max = std::cos(options.max_normal_deg * M_PI / 180.0);
  const size_t needed = std::max<size_t>(
      30, static_cast<size_t>(options.min_shell_fraction * static_cast<double>(points.size())));
  std::vector<char> taken(points.size(), 0);
  std::mt19937_64 rng(12345);
  for (int round = 0; round < options.max_planes; ++round) {
    std::vector<size_t> free;
    for (size_t i = 0; i < points.size(); ++i)
      if (!taken[i]) free.push_back(i);
    if (free.size() < needed) break;
    std::uniform_int_distribution<size_t> pick(0, free.size() - 1);
    Plane best;
    size_t best_count = 0;
    for (int it = 0; it < 300; ++it) {
      // A plane from one point and its normal, checked by a second point's normal.
      const size_t i = free[pick(rng)];
      Plane plane;
      plane.normal = normals[i].normalized();
      plane.offset = plane.normal.dot(points[i]);
      size_t count = 0;
      for (size_t j : free)
        count += OnPlane(plane, points[j], normals[j], options.inlier_m, cos_max) ? 1 : 0;
      if (count > best_count) {
        best_count = count;
        best = plane;
      }
    }
    if (best_count < needed) break;
    std::vector<Eigen::Vector3d> inliers;
    for (size_t j : free)
      if (OnPlane(best, points[j], normals[j], options.inlier_m, cos_max))
        inliers.push_back(points[j]);
    const Plane refined = FitPlane(inliers, best.normal);
    for (size_t j : free)
      if (OnPlane(refined, points[j], normals[j], options.inlier_m, cos_max)) taken[j] = 1;
    planes.push_back(refined);
  }
  return planes;
}

namespace {

// Marks the triangles of `mesh` selected by `candidate` that lie on one of `planes`.
std::vector<char> OnSupport(const Mesh& mesh, const std::vector<Plane>& planes,
                            const std::vector<char>& candidate, const SupportOptions& options) {
  std::vector<char> support(mesh.triangles.size(), 0);
  if (planes.empty()) return support;
  const double cos_max = std::cos(options.max_normal_deg * M_PI / 180.0);
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    if (!candidate[t]) continue;
    for (const Plane& plane : planes) {
      bool all = true;
      for (int c = 0; c < 3 && all; ++c) {
        const int v = mesh.triangles[t][c];
        all = OnPlane(plane, mesh.vertices[v].cast<double>(), mesh.normals[v].cast<double>(),
                      options.inlier_m, cos_max);
      }
      if (all) {
        support[t] = 1;
        break;
      }
    }
  }
  return support;
}

}  // namespace

size_t RemoveSupport(LabelMesh* mesh, const Annotations& annotations,
                     const SupportOptions& options) {
  options.Validate();
  if (!mesh->mesh.HasNormals()) mesh->mesh.ComputeVertexNormals();
  size_t released = 0;
  for (size_t k = 0; k < annotations.boxes.size(); ++k) {
    const std::vector<Plane> planes =
        FindSupportPlanes(mesh->mesh, annotations.boxes[k].box, options);
    std::vector<char> owned(mesh->owner.size(), 0);
    for (size_t t = 0; t < owned.size(); ++t) owned[t] = mesh->owner[t] == static_cast<int>(k);
    const std::vector<char> support = OnSupport(mesh->mesh, planes, owned, options);
    for (size_t t = 0; t < support.size(); ++t) {
      if (support[t]) {
        mesh->owner[t] = -1;
        ++released;
      }
    }
  }
  return released;
}

LabelMesh SurfaceLabelMesh(const Mesh& scene, const Annotations& annotations,
                           const SupportSurfaceOptions* support, const OwnershipOptions& reach,
                           size_t* support_triangles) {
  reach.Validate();
  if (support) support->Validate();
  return SurfaceLabelMesh(scene, BuildSurfaceGraph(scene), nullptr, annotations, support, reach,
                          support_triangles);
}

LabelMesh SurfaceLabelMesh(const Mesh& scene, const SurfaceGraph& graph,
                           const SceneSegments* segments, const Annotations& annotations,
                           const SupportSurfaceOptions* support, const OwnershipOptions& reach,
                           size_t* support_triangles) {
  SL_CHECK(graph.size() == static_cast<int>(scene.triangles.size()));
  reach.Validate();
  if (support) support->Validate();
  std::vector<OrientedBox> boxes, reaches;
  for (const BoxAnnotation& b : annotations.boxes) {
    boxes.push_back(b.box);
    reaches.push_back(BoxReach(b.box, reach));
  }
  std::vector<int32_t> surfaces(graph.size(), -1);
  if (support) surfaces = FindSupportSurfaces(graph, reaches, *support).surface;
  if (support_triangles) {
    *support_triangles = 0;
    for (int t = 0; t < graph.size(); ++t) {
      if (surfaces[t] < 0) continue;
      const Eigen::Vector3d c = graph.centroid[t].cast<double>();
      *support_triangles += std::any_of(reaches.begin(), reaches.end(),
                                        [&](const OrientedBox& r) { return r.Contains(c); });
    }
  }
  LabelMesh out;
  out.mesh = scene;
  std::vector<int32_t> at_level;
  if (reach.segment_inside_fraction > 0 && !boxes.empty())
    at_level = segments ? segments->NodesAt(reach.segment_level)
                        : SegmentScene(graph).NodesAt(reach.segment_level);
  out.owner = OwnSurfaces(graph, surfaces, boxes, reach, at_level.empty() ? nullptr : &at_level);
  return out;
}

namespace {

// The owners of a coarse label mesh near a point: its triangles' centroids in a point grid.
class CoarseOwners {
 public:
  static constexpr int kNone = -2;

  CoarseOwners(const LabelMesh& mesh, const std::vector<Eigen::AlignedBox3d>& regions,
               double radius)
      : radius_(radius), grid_(radius) {
    const Mesh& m = mesh.mesh;
    for (size_t t = 0; t < m.triangles.size(); ++t) {
      const Eigen::Vector3i& tri = m.triangles[t];
      const Eigen::Vector3f c =
          (m.vertices[tri.x()] + m.vertices[tri.y()] + m.vertices[tri.z()]) / 3.0f;
      bool wanted = false;
      for (const Eigen::AlignedBox3d& r : regions) wanted = wanted || r.contains(c.cast<double>());
      if (!wanted) continue;
      Eigen::Vector3f n = m.normals[tri.x()] + m.normals[tri.y()] + m.normals[tri.z()];
      n = n.norm() > 0 ? n.normalized() : Eigen::Vector3f::Zero();
      grid_.Add(c, static_cast<int>(entries_.size()));
      entries_.push_back({c, n, mesh.owner[t]});
    }
  }

  // The owner of the nearest coarse triangle within the radius whose normal is within 60 degrees
  // of `normal`; kNone when there is none.
  int Owner(const Eigen::Vector3f& p, const Eigen::Vector3f& normal) const {
    float best = static_cast<float>(radius_ * radius_);
    int owner = kNone;
    grid_.ForEachNear(p, [&](int i) {
      const Entry& e = entries_[i];
      const float d2 = (e.centroid - p).squaredNorm();
      if (d2 < best && e.normal.dot(normal) > 0.5f) {
        best = d2;
        owner = e.owner;
      }
    });
    return owner;
  }

 private:
  struct Entry {
    Eigen::Vector3f centroid, normal;
    int owner;
  };
  double radius_;
  PointGrid grid_;
  std::vector<Entry> entries_;
};

// One box's fine volume, bounded by its region, and that region's corners.
struct BoxVolume {
  std::unique_ptr<TsdfVolume> volume;
  std::array<Eigen::Vector3d, 8> region;
};

// How far behind the surface box k's re-fusion updates (TsdfOptions::behind_voxels): a box thinner
// than twice the truncation distance holds an object that the views from its far side would
// widen, so it gets the shorter band.
double BehindVoxels(const OrientedBox& box, double voxel_size, const RefineOptions& options) {
  const bool thin = box.dimensions.minCoeff() < 2 * options.truncation_voxels * voxel_size;
  return thin && options.thin_behind_voxels > 0 ? options.thin_behind_voxels
                                                : options.behind_voxels;
}

std::vector<BoxVolume> BoxVolumes(const std::vector<Eigen::AlignedBox3d>& regions,
                                  const std::vector<double>& voxel_sizes,
                                  const Annotations& annotations, const RefineOptions& options) {
  std::vector<BoxVolume> volumes;
  for (size_t k = 0; k < regions.size(); ++k) {
    const Eigen::AlignedBox3d& r = regions[k];
    BoxVolume bv;
    if (!r.isEmpty()) {
      TsdfOptions o;
      o.voxel_size = voxel_sizes[k];
      o.truncation_voxels = options.truncation_voxels;
      o.behind_voxels = BehindVoxels(annotations.boxes[k].box, o.voxel_size, options);
      o.max_depth = options.max_depth;
      o.allocation_stride = 1;
      o.bounds = r;
      bv.volume = std::make_unique<TsdfVolume>(o);
      for (int c = 0; c < 8; ++c)
        bv.region[c] = r.corner(static_cast<Eigen::AlignedBox3d::CornerType>(c));
    }
    volumes.push_back(std::move(bv));
  }
  return volumes;
}

// Each box's fine voxel: options.voxel_size, or coarser where what it owns (surface ownership)
// has more than options.max_cells faces of it.
std::vector<double> FineVoxelSizes(const LabelMesh& mesh, int num_boxes,
                                   const RefineOptions& options, bool surface_owners) {
  std::vector<double> area(num_boxes, 0.0);
  if (surface_owners) {
    for (size_t t = 0; t < mesh.owner.size(); ++t) {
      if (mesh.owner[t] < 0) continue;
      const Eigen::Vector3i& tri = mesh.mesh.triangles[t];
      const Eigen::Vector3d a = mesh.mesh.vertices[tri.x()].cast<double>();
      const Eigen::Vector3d b = mesh.mesh.vertices[tri.y()].cast<double>();
      const Eigen::Vector3d c = mesh.mesh.vertices[tri.z()].cast<double>();
      area[mesh.owner[t]] += 0.5 * (b - a).cross(c - a).norm();
    }
  }
  std::vector<double> voxel(num_boxes);
  for (int k = 0; k < num_boxes; ++k)
    voxel[k] = std::max(options.voxel_size, std::sqrt(area[k] / options.max_cells));
  return voxel;
}

// The region each box fuses: what it owns (surface ownership) or the box, grown by the margin.
std::vector<Eigen::AlignedBox3d> FineRegions(const LabelMesh& mesh, const Annotations& annotations,
                                             const RefineOptions& options, bool surface_owners) {
  const size_t num_boxes = annotations.boxes.size();
  std::vector<Eigen::AlignedBox3d> regions(num_boxes);
  if (!surface_owners) {
    for (size_t k = 0; k < num_boxes; ++k)
      regions[k] = annotations.boxes[k].box.WorldBounds(options.margin_m);
    return regions;
  }
  for (size_t t = 0; t < mesh.owner.size(); ++t) {
    const int k = mesh.owner[t];
    if (k < 0) continue;
    for (int c = 0; c < 3; ++c)
      regions[k].extend(mesh.mesh.vertices[mesh.mesh.triangles[t][c]].cast<double>());
  }
  for (Eigen::AlignedBox3d& r : regions) {
    if (r.isEmpty()) continue;
    r.min().array() -= options.margin_m;
    r.max().array() += options.margin_m;
  }
  return regions;
}

// Whether a region may be seen by a camera at `world_from_camera`: some corner in front and the
// projected corners' bounds overlapping the image.
bool RegionInView(const std::array<Eigen::Vector3d, 8>& region, const PinholeCamera& camera,
                  const Rigid3d& world_from_camera) {
  const Rigid3d camera_from_world = world_from_camera.Inverse();
  double u0 = 1e18, v0 = 1e18, u1 = -1e18, v1 = -1e18;
  for (const Eigen::Vector3d& c : region) {
    const Eigen::Vector3d q = camera_from_world * c;
    if (q.z() < 0.05) return true;  // too close to judge: fuse it
    const Eigen::Vector2d uv = camera.Project(q);
    u0 = std::min(u0, uv.x());
    v0 = std::min(v0, uv.y());
    u1 = std::max(u1, uv.x());
    v1 = std::max(v1, uv.y());
  }
  return u1 >= 0 && v1 >= 0 && u0 < camera.width && v0 < camera.height;
}

// Fuses every used frame's depth into each box volume that may see it: frames are read in
// parallel and fused in order, boxes in parallel.
void FuseBoxVolumes(const SceneFrames& frames, const std::vector<Rigid3d>& poses,
                    const std::vector<char>& use, std::vector<BoxVolume>* volumes) {
  struct Item {
    int index = -1;
    cv::Mat depth;
  };
  const PinholeCamera& depth_camera = frames.depth_camera();
  const int num_boxes = static_cast<int>(volumes->size());
  int next = 0;
  const int n = frames.size();
  tbb::parallel_pipeline(
      8,
      tbb::make_filter<void, int>(tbb::filter_mode::serial_in_order, [&](tbb::flow_control& fc) {
        while (next < n && !use[next]) ++next;
        if (next >= n) {
          fc.stop();
          return -1;
        }
        return next++;
      }) & tbb::make_filter<int, Item>(tbb::filter_mode::parallel, [&](int i) {
        return Item{i, frames.LoadDepth(i)};
      }) & tbb::make_filter<Item, void>(tbb::filter_mode::serial_in_order, [&](const Item& item) {
        tbb::parallel_for(0, num_boxes, [&](int k) {
          BoxVolume& bv = (*volumes)[k];
          if (!bv.volume || !RegionInView(bv.region, depth_camera, poses[item.index])) return;
          bv.volume->Integrate(item.depth, depth_camera, cv::Mat(), PinholeCamera(),
                               poses[item.index]);
        });
      }));
}

// Fine triangles the coarse mesh has nothing near (keep 2: a thin part it missed, or a patch of
// floor it had a hole in) stay only when they touch the box's owned fine surface (keep 1) through
// the fine mesh; all kept triangles end up 1.
void KeepUnownedOnlyBesideOwned(const Mesh& m, std::vector<char>* keep) {
  std::vector<int> parent(m.vertices.size());
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](int v) {
    while (parent[v] != v) v = parent[v] = parent[parent[v]];
    return v;
  };
  for (size_t t = 0; t < keep->size(); ++t) {
    if (!(*keep)[t]) continue;
    const Eigen::Vector3i& tri = m.triangles[t];
    parent[find(tri.y())] = find(tri.x());
    parent[find(tri.z())] = find(tri.x());
  }
  std::vector<char> owned_root(m.vertices.size(), 0);
  for (size_t t = 0; t < keep->size(); ++t)
    if ((*keep)[t] == 1) owned_root[find(m.triangles[t].x())] = 1;
  for (size_t t = 0; t < keep->size(); ++t)
    if ((*keep)[t] == 2) (*keep)[t] = owned_root[find(m.triangles[t].x())];
}

// A box's fine mesh: the triangles of its volume that are box k's (see RefineObjects: by the
// coarse owners when given, else those that meet the box less those on the support planes, when
// `support` is given, found in the coarse `scene`), simplified when large.
Mesh FineBoxMesh(const TsdfVolume& volume, int k, const OrientedBox& box, const Mesh& scene,
                 const RefineOptions& options, const SupportOptions* support,
                 const CoarseOwners* owners) {
  const Mesh m = volume.ExtractMesh(options.min_weight);
  std::vector<char> keep(m.triangles.size(), 0);
  for (size_t t = 0; t < m.triangles.size(); ++t) {
    const Eigen::Vector3i& tri = m.triangles[t];
    const Eigen::Vector3f& a = m.vertices[tri.x()];
    const Eigen::Vector3f& b = m.vertices[tri.y()];
    const Eigen::Vector3f& c = m.vertices[tri.z()];
    if (!owners) {
      keep[t] = box.MeetsTriangle(a.cast<double>(), b.cast<double>(), c.cast<double>());
      continue;
    }
    const Eigen::Vector3f centroid = (a + b + c) / 3.0f;
    Eigen::Vector3f n = m.normals[tri.x()] + m.normals[tri.y()] + m.normals[tri.z()];
    n = n.norm() > 0 ? n.normalized() : Eigen::Vector3f::Zero();
    const int owner = owners->Owner(centroid, n);
    keep[t] = owner == k ? 1
              : owner == CoarseOwners::kNone &&
                      box.Contains(centroid.cast<double>(), options.unowned_margin_m)
                  ? 2
                  : 0;
  }
  if (owners) KeepUnownedOnlyBesideOwned(m, &keep);
  if (support && !owners) {
    const std::vector<Plane> planes = FindSupportPlanes(scene, box, *support);
    const std::vector<char> on = OnSupport(m, planes, keep, *support);
    for (size_t t = 0; t < keep.size(); ++t) keep[t] = keep[t] && !on[t];
  }
  Mesh fine = m.SelectTriangles(keep);
  if (options.simplify_error_m > 0 && fine.triangles.size() > 1000)
    fine = SimplifyMesh(fine, fine.triangles.size() / 4, options.simplify_error_m);
  return fine;
}

// Replaces the coarse triangles each refined box owns by its fine mesh.
void ReplaceCoarseTriangles(std::vector<Mesh>* fine, LabelMesh* mesh, RefineStats* stats) {
  const int num_boxes = static_cast<int>(fine->size());
  std::vector<char> keep(mesh->owner.size(), 1);
  std::vector<char> refined(num_boxes, 0);
  for (int k = 0; k < num_boxes; ++k) refined[k] = !(*fine)[k].triangles.empty();
  for (size_t t = 0; t < keep.size(); ++t) {
    const int k = mesh->owner[t];
    if (k >= 0 && refined[k]) {
      keep[t] = 0;
      ++stats->coarse_triangles_replaced;
    }
  }
  LabelMesh out;
  out.mesh = mesh->mesh.SelectTriangles(keep);
  for (size_t t = 0; t < keep.size(); ++t)
    if (keep[t]) out.owner.push_back(mesh->owner[t]);
  for (int k = 0; k < num_boxes; ++k) {
    if (!refined[k]) continue;
    Mesh& m = (*fine)[k];
    if (out.mesh.HasColors() && !m.HasColors())
      m.colors.assign(m.vertices.size(), Eigen::Vector3f(0.5f, 0.5f, 0.5f));
    out.mesh.Append(m);
    out.owner.insert(out.owner.end(), m.triangles.size(), k);
    stats->fine_triangles += m.triangles.size();
    ++stats->boxes_refined;
  }
  *mesh = std::move(out);
}

}  // namespace

RefineStats RefineObjects(const SceneFrames& frames, const std::vector<Rigid3d>& poses,
                          const std::vector<char>& use, const Annotations& annotations,
                          const RefineOptions& options, const SupportOptions* support,
                          bool surface_owners, LabelMesh* mesh) {
  const auto start = std::chrono::steady_clock::now();
  options.Validate();
  if (support) support->Validate();
  SL_CHECK(static_cast<int>(poses.size()) == frames.size());
  SL_CHECK(use.size() == poses.size());
  const int num_boxes = static_cast<int>(annotations.boxes.size());
  RefineStats stats;
  if (num_boxes == 0) return stats;
  if (!mesh->mesh.HasNormals()) mesh->mesh.ComputeVertexNormals();

  const std::vector<Eigen::AlignedBox3d> regions =
      FineRegions(*mesh, annotations, options, surface_owners);
  stats.voxel_sizes = FineVoxelSizes(*mesh, num_boxes, options, surface_owners);
  std::vector<BoxVolume> volumes = BoxVolumes(regions, stats.voxel_sizes, annotations, options);
  FuseBoxVolumes(frames, poses, use, &volumes);
  std::unique_ptr<CoarseOwners> owners;
  if (surface_owners)
    owners = std::make_unique<CoarseOwners>(*mesh, regions, options.owner_radius_m);
  std::vector<Mesh> fine(num_boxes);
  tbb::parallel_for(0, num_boxes, [&](int k) {
    if (!volumes[k].volume) return;
    fine[k] = FineBoxMesh(*volumes[k].volume, k, annotations.boxes[k].box, mesh->mesh, options,
                          support, owners.get());
    volumes[k].volume.reset();
  });
  for (int k = 0; k < num_boxes; ++k)
    if (fine[k].triangles.empty()) stats.voxel_sizes[k] = 0.0;
  ReplaceCoarseTriangles(&fine, mesh, &stats);
  stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return stats;
}

}  // namespace scenelabel

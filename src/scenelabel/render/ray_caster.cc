#include "scenelabel/render/ray_caster.h"

#include <embree3/rtcore.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

#include "scenelabel/util/error.h"

namespace scenelabel {

namespace {

// The triangle buffers of one mesh as Embree holds them.
struct TriangleBuffers {
  const float* vertices = nullptr;  // xyz per vertex
  const unsigned* indices = nullptr;
};

// The point of triangle (a, b, c) closest to p, by the Voronoi region p falls in: a vertex, an
// edge, or the face.
Eigen::Vector3f ClosestPointOnTriangle(const Eigen::Vector3f& p, const Eigen::Vector3f& a,
                                       const Eigen::Vector3f& b, const Eigen::Vector3f& c) {
  const Eigen::Vector3f ab = b - a, ac = c - a, ap = p - a;
  const float d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Eigen::Vector3f bp = p - b;
  const float d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const float vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + ab * (d1 / (d1 - d3));
  const Eigen::Vector3f cp = p - c;
  const float d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const float vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + ac * (d2 / (d2 - d6));
  const float va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0)
    return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
  const float sum = va + vb + vc;
  if (!(sum > 0)) return a;  // degenerate triangle
  return a + ab * (vb / sum) + ac * (vc / sum);
}

struct DistanceQuery {
  const std::vector<TriangleBuffers>* meshes = nullptr;
  float best = std::numeric_limits<float>::infinity();
};

// Embree calls this for each triangle whose bounds meet the query sphere; shrinking the radius
// prunes the rest of the traversal.
bool VisitTriangle(RTCPointQueryFunctionArguments* args) {
  auto* query = static_cast<DistanceQuery*>(args->userPtr);
  const TriangleBuffers& mesh = (*query->meshes)[args->geomID];
  const unsigned* f = mesh.indices + 3 * size_t{args->primID};
  const auto vertex = [&](unsigned i) {
    return Eigen::Vector3f(Eigen::Map<const Eigen::Vector3f>(mesh.vertices + 3 * size_t{i}));
  };
  const Eigen::Vector3f p(args->query->x, args->query->y, args->query->z);
  const float d = (ClosestPointOnTriangle(p, vertex(f[0]), vertex(f[1]), vertex(f[2])) - p).norm();
  if (d >= query->best) return false;
  query->best = d;
  args->query->radius = d;
  return true;
}

}  // namespace

struct RayCaster::Impl {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  std::vector<TriangleBuffers> buffers;
  int num_meshes = 0;
  bool committed = false;

  ~Impl() {
    if (scene != nullptr) rtcReleaseScene(scene);
    if (device != nullptr) rtcReleaseDevice(device);
  }
};

RayCaster::RayCaster() : impl_(std::make_unique<Impl>()) {
  impl_->device = rtcNewDevice(nullptr);
  SL_CHECK_MSG(impl_->device != nullptr, "Embree device creation failed");
  impl_->scene = rtcNewScene(impl_->device);
  rtcSetSceneBuildQuality(impl_->scene, RTC_BUILD_QUALITY_MEDIUM);
}

RayCaster::~RayCaster() = default;

int RayCaster::AddMesh(const Mesh& mesh) {
  SL_CHECK(!impl_->committed);
  RTCGeometry geometry = rtcNewGeometry(impl_->device, RTC_GEOMETRY_TYPE_TRIANGLE);
  float* vertices = static_cast<float*>(
      rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                              3 * sizeof(float), mesh.vertices.size()));
  for (size_t i = 0; i < mesh.vertices.size(); ++i) {
    for (int k = 0; k < 3; ++k) vertices[3 * i + k] = mesh.vertices[i][k];
  }
  unsigned* indices = static_cast<unsigned*>(
      rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                              3 * sizeof(unsigned), mesh.triangles.size()));
  for (size_t i = 0; i < mesh.triangles.size(); ++i) {
    for (int k = 0; k < 3; ++k) indices[3 * i + k] = static_cast<unsigned>(mesh.triangles[i][k]);
  }
  rtcCommitGeometry(geometry);
  impl_->buffers.push_back({vertices, indices});
  const unsigned id = rtcAttachGeometry(impl_->scene, geometry);
  rtcReleaseGeometry(geometry);
  SL_CHECK(static_cast<int>(id) == impl_->num_meshes);
  return impl_->num_meshes++;
}

void RayCaster::Commit() {
  rtcCommitScene(impl_->scene);
  impl_->committed = true;
}

RayHit RayCaster::Intersect(const Eigen::Vector3f& origin, const Eigen::Vector3f& direction,
                            float t_near, float t_far) const {
  SL_CHECK(impl_->committed);
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRayHit rh;
  rh.ray.org_x = origin.x();
  rh.ray.org_y = origin.y();
  rh.ray.org_z = origin.z();
  rh.ray.dir_x = direction.x();
  rh.ray.dir_y = direction.y();
  rh.ray.dir_z = direction.z();
  rh.ray.tnear = t_near;
  rh.ray.tfar = t_far;
  rh.ray.mask = 0xFFFFFFFFu;
  rh.ray.flags = 0;
  rh.ray.time = 0;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(impl_->scene, &context, &rh);
  RayHit hit;
  if (rh.hit.geomID != RTC_INVALID_GEOMETRY_ID) {
    hit.t = rh.ray.tfar;
    hit.mesh = static_cast<int>(rh.hit.geomID);
    hit.triangle = static_cast<int>(rh.hit.primID);
    hit.u = rh.hit.u;
    hit.v = rh.hit.v;
  }
  return hit;
}

float RayCaster::Distance(const Eigen::Vector3f& point, float max_distance) const {
  SL_CHECK(impl_->committed);
  RTCPointQuery query;
  query.x = point.x();
  query.y = point.y();
  query.z = point.z();
  query.time = 0;
  query.radius = max_distance;
  RTCPointQueryContext context;
  rtcInitPointQueryContext(&context);
  DistanceQuery state;
  state.meshes = &impl_->buffers;
  rtcPointQuery(impl_->scene, &query, &context, VisitTriangle, &state);
  return state.best <= max_distance ? state.best : std::numeric_limits<float>::infinity();
}

void RayCaster::Render(const PinholeCamera& camera, const Rigid3d& world_from_camera,
                       HitImage* out) const {
  SL_CHECK(impl_->committed);
  out->width = camera.width;
  out->height = camera.height;
  const size_t n = static_cast<size_t>(camera.width) * camera.height;
  out->depth.assign(n, 0.0f);
  out->mesh.assign(n, -1);
  out->triangle.assign(n, -1);
  out->u.assign(n, 0.0f);
  out->v.assign(n, 0.0f);
  const Eigen::Matrix3f rotation = world_from_camera.rotation.toRotationMatrix().cast<float>();
  const Eigen::Vector3f origin = world_from_camera.translation.cast<float>();
  tbb::parallel_for(
      tbb::blocked_range<int>(0, camera.height), [&](const tbb::blocked_range<int>& rows) {
        for (int row = rows.begin(); row < rows.end(); ++row) {
          for (int col = 0; col < camera.width; ++col) {
            // Ray through the pixel centre with z = 1 in the camera frame, so t is the depth z.
            const Eigen::Vector3f dir_in_camera(static_cast<float>((col - camera.cx) / camera.fx),
                                                static_cast<float>((row - camera.cy) / camera.fy),
                                                1.0f);
            const RayHit hit = Intersect(origin, rotation * dir_in_camera, 0.0f);
            if (!hit.Valid()) continue;
            const size_t i = out->Index(row, col);
            out->depth[i] = hit.t;
            out->mesh[i] = hit.mesh;
            out->triangle[i] = hit.triangle;
            out->u[i] = hit.u;
            out->v[i] = hit.v;
          }
        }
      });
}

}  // namespace scenelabel

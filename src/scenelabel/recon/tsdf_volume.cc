#include "scenelabel/recon/tsdf_volume.h"

#include <tbb/blocked_range.h>
#include <tbb/combinable.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <optional>
#include <string>

// The marching-cubes case tables (edge and triangle tables, corner and edge layout) as Open3D
// ships them in its public headers; we include them rather than retype 4 KB of constants.
#include <open3d/pipelines/integration/MarchingCubesConst.h>

#include "scenelabel/util/error.h"

namespace scenelabel {

bool ValidBehindVoxels(double behind, double truncation_voxels) {
  return behind == 0 || (behind >= 1 && behind <= truncation_voxels);
}

void TsdfOptions::Validate() const {
  if (!(voxel_size >= 0.001 && voxel_size <= 0.2))
    throw OptionError("voxel_size", "metres in 0.001..0.2");
  if (!(truncation_voxels >= 1.5 && truncation_voxels <= 20))
    throw OptionError("truncation_voxels", "voxels in 1.5..20");
  if (!ValidBehindVoxels(behind_voxels, truncation_voxels))
    throw OptionError("behind_voxels", kBehindVoxelsRange);
  if (!(min_depth >= 0)) throw OptionError("min_depth", "metres >= 0");
  if (!(max_depth > min_depth && max_depth <= 20))
    throw OptionError("max_depth", "metres in (min_depth, 20]");
  if (!(max_weight >= 1)) throw OptionError("max_weight", "a number >= 1");
  if (allocation_stride < 1 || allocation_stride > 8)
    throw OptionError("allocation_stride", "an integer in 1..8");
}

TsdfVolume::TsdfVolume(const TsdfOptions& options) : options_(options) { options_.Validate(); }
TsdfVolume::~TsdfVolume() = default;

uint64_t TsdfVolume::Key(const Eigen::Vector3i& c) {
  constexpr uint64_t kMask = (1ull << 21) - 1;
  return ((static_cast<uint64_t>(c.x()) & kMask) << 42) |
         ((static_cast<uint64_t>(c.y()) & kMask) << 21) | (static_cast<uint64_t>(c.z()) & kMask);
}

const TsdfVolume::Block* TsdfVolume::FindBlock(const Eigen::Vector3i& coord) const {
  const auto it = index_.find(Key(coord));
  return it == index_.end() ? nullptr : blocks_[it->second].get();
}

size_t TsdfVolume::MemoryBytes() const {
  return blocks_.size() * (sizeof(Block) + sizeof(std::unique_ptr<Block>)) +
         index_.size() * (sizeof(uint64_t) + sizeof(int32_t) + 2 * sizeof(void*));
}

std::pair<float, float> TsdfVolume::Sample(const Eigen::Vector3d& point) const {
  const Eigen::Vector3d g = point / options_.voxel_size;
  const Eigen::Vector3i v(static_cast<int>(std::lround(g.x())),
                          static_cast<int>(std::lround(g.y())),
                          static_cast<int>(std::lround(g.z())));
  const Eigen::Vector3i b(static_cast<int>(std::floor(v.x() / double(kBlockSize))),
                          static_cast<int>(std::floor(v.y() / double(kBlockSize))),
                          static_cast<int>(std::floor(v.z() / double(kBlockSize))));
  const Block* block = FindBlock(b);
  if (!block) return {1.0f, 0.0f};
  const Eigen::Vector3i l = v - b * kBlockSize;
  const Voxel& voxel = block->voxels[(l.z() * kBlockSize + l.y()) * kBlockSize + l.x()];
  return {voxel.tsdf * static_cast<float>(options_.truncation_voxels * options_.voxel_size),
          voxel.weight};
}

struct TsdfVolume::Frame {
  const cv::Mat& depth_m;
  const PinholeCamera& depth_camera;
  const cv::Mat& color_bgr;  // may be empty
  const PinholeCamera& color_camera;
  Rigid3d world_from_camera;
  Rigid3d camera_from_world;
  float min_depth = 0, max_depth = 0;
  double truncation = 0;  // metres
};

Eigen::Vector3i TsdfVolume::CoordOfKey(uint64_t key) {
  auto field = [](uint64_t v) {
    int x = static_cast<int>(v & ((1u << 21) - 1));
    if (x & (1 << 20)) x -= (1 << 21);
    return x;
  };
  return Eigen::Vector3i(field(key >> 42), field(key >> 21), field(key));
}

void TsdfVolume::Integrate(const cv::Mat& depth_m, const PinholeCamera& depth_camera,
                           const cv::Mat& color_bgr, const PinholeCamera& color_camera,
                           const Rigid3d& world_from_camera) {
  SL_CHECK(depth_m.type() == CV_32FC1);
  SL_CHECK(depth_m.cols == depth_camera.width && depth_m.rows == depth_camera.height);
  if (!color_bgr.empty()) {
    SL_CHECK(color_bgr.type() == CV_8UC3);
    SL_CHECK(color_bgr.cols == color_camera.width && color_bgr.rows == color_camera.height);
  }
  const Frame frame{depth_m,
                    depth_camera,
                    color_bgr,
                    color_camera,
                    world_from_camera,
                    world_from_camera.Inverse(),
                    static_cast<float>(options_.min_depth),
                    static_cast<float>(options_.max_depth),
                    options_.truncation_voxels * options_.voxel_size};
  const std::vector<Block*> touched = AllocateBlocks(BandBlockKeys(frame));
  tbb::parallel_for(tbb::blocked_range<size_t>(0, touched.size(), 4), [&](const auto& range) {
    for (size_t bi = range.begin(); bi < range.end(); ++bi) UpdateBlock(frame, touched[bi]);
  });
}

std::vector<uint64_t> TsdfVolume::BandBlockKeys(const Frame& frame) const {
  const cv::Mat& depth_m = frame.depth_m;
  const double block_m = options_.voxel_size * kBlockSize;
  const double trunc = frame.truncation;
  const Eigen::Matrix3d R = frame.world_from_camera.rotation.toRotationMatrix();
  const Eigen::Vector3d t = frame.world_from_camera.translation;
  const int stride = options_.allocation_stride;
  const bool bounded = !options_.bounds.isEmpty();
  const Eigen::AlignedBox3d bounds(options_.bounds.min() - Eigen::Vector3d::Constant(block_m),
                                   options_.bounds.max() + Eigen::Vector3d::Constant(block_m));
  tbb::combinable<std::vector<uint64_t>> local_keys;
  tbb::parallel_for(tbb::blocked_range<int>(0, depth_m.rows, 8), [&](const auto& range) {
    auto& keys = local_keys.local();
    for (int row = range.begin(); row < range.end(); ++row) {
      if (row % stride) continue;
      const float* d = depth_m.ptr<float>(row);
      for (int col = 0; col < depth_m.cols; col += stride) {
        const float z = d[col];
        if (!(z >= frame.min_depth && z <= frame.max_depth)) continue;
        const Eigen::Vector3d ray = frame.depth_camera.Unproject({double(col), double(row)}, 1.0);
        const double ray_norm = ray.norm();
        // Walk the band [z - trunc, z + trunc] along the ray in steps shorter than a block.
        const double dz = trunc / ray_norm;
        const int steps = std::max(2, static_cast<int>(std::ceil(2 * trunc / (0.5 * block_m))));
        for (int s = 0; s <= steps; ++s) {
          const double zz = z - dz + 2 * dz * s / steps;
          if (zz <= 0) continue;
          const Eigen::Vector3d p = R * (ray * zz) + t;
          if (bounded && !bounds.contains(p)) continue;
          const Eigen::Vector3i c(static_cast<int>(std::floor(p.x() / block_m)),
                                  static_cast<int>(std::floor(p.y() / block_m)),
                                  static_cast<int>(std::floor(p.z() / block_m)));
          keys.push_back(Key(c));
        }
      }
    }
  });
  std::vector<uint64_t> keys;
  local_keys.combine_each(
      [&](const std::vector<uint64_t>& k) { keys.insert(keys.end(), k.begin(), k.end()); });
  std::sort(keys.begin(), keys.end());
  keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
  return keys;
}

std::vector<TsdfVolume::Block*> TsdfVolume::AllocateBlocks(const std::vector<uint64_t>& keys) {
  std::vector<Block*> touched;
  touched.reserve(keys.size());
  for (uint64_t key : keys) {
    auto [it, inserted] = index_.try_emplace(key, static_cast<int32_t>(blocks_.size()));
    if (inserted) {
      auto block = std::make_unique<Block>();
      block->coord = CoordOfKey(key);
      blocks_.push_back(std::move(block));
    }
    touched.push_back(blocks_[it->second].get());
  }
  return touched;
}

namespace {

// Blends one colour observation into a voxel's running colour average.
void BlendColor(const uint8_t* bgr, TsdfVolume::Voxel* v) {
  const int cw = v->color_weight;
  auto blend = [cw](uint8_t old_value, uint8_t new_value) {
    return static_cast<uint8_t>((old_value * cw + new_value + (cw + 1) / 2) / (cw + 1));
  };
  v->r = blend(v->r, bgr[2]);
  v->g = blend(v->g, bgr[1]);
  v->b = blend(v->b, bgr[0]);
  if (cw < 255) v->color_weight = static_cast<uint8_t>(cw + 1);
}

// The pixel of `camera` that camera-frame point `p` (with 1 / p.z() given) projects to, or
// nullopt outside an image of `cols` x `rows`.
std::optional<cv::Point> ProjectToPixel(const PinholeCamera& camera, const Eigen::Vector3d& p,
                                        double inv_z, int cols, int rows) {
  const int col = static_cast<int>(std::lround(camera.fx * p.x() * inv_z + camera.cx));
  const int row = static_cast<int>(std::lround(camera.fy * p.y() * inv_z + camera.cy));
  if (col < 0 || row < 0 || col >= cols || row >= rows) return std::nullopt;
  return cv::Point(col, row);
}

}  // namespace

void TsdfVolume::UpdateBlock(const Frame& frame, Block* block) const {
  const double voxel = options_.voxel_size;
  const Eigen::Matrix3d Rc = frame.camera_from_world.rotation.toRotationMatrix();
  const Eigen::Vector3d tc = frame.camera_from_world.translation;
  const float inv_trunc = static_cast<float>(1.0 / frame.truncation);
  const float min_value = static_cast<float>(-options_.BehindVoxels() / options_.truncation_voxels);
  const float max_weight = options_.max_weight;
  const bool has_color = !frame.color_bgr.empty();
  const Eigen::Vector3d origin = block->coord.cast<double>() * (voxel * kBlockSize);
  const Eigen::Vector3d base = Rc * origin + tc;
  const Eigen::Vector3d step_x = Rc.col(0) * voxel;
  const Eigen::Vector3d step_y = Rc.col(1) * voxel;
  const Eigen::Vector3d step_z = Rc.col(2) * voxel;
  for (int z = 0; z < kBlockSize; ++z) {
    for (int y = 0; y < kBlockSize; ++y) {
      Eigen::Vector3d p = base + step_z * z + step_y * y;
      Voxel* v = &block->voxels[static_cast<size_t>(z * kBlockSize + y) * kBlockSize];
      for (int x = 0; x < kBlockSize; ++x, p += step_x, ++v) {
        if (p.z() <= 1e-6) continue;
        const double inv_z = 1.0 / p.z();
        const auto pixel =
            ProjectToPixel(frame.depth_camera, p, inv_z, frame.depth_m.cols, frame.depth_m.rows);
        if (!pixel) continue;
        const float d = frame.depth_m.ptr<float>(pixel->y)[pixel->x];
        if (!(d >= frame.min_depth && d <= frame.max_depth)) continue;
        const float sdf = d - static_cast<float>(p.z());
        if (sdf * inv_trunc < min_value) continue;
        const float value = std::min(1.0f, sdf * inv_trunc);
        const float w = v->weight;
        v->tsdf = (v->tsdf * w + value) / (w + 1.0f);
        v->weight = std::min(max_weight, w + 1.0f);
        if (!has_color || std::abs(value) >= 0.5f) continue;
        const auto cpixel = ProjectToPixel(frame.color_camera, p, inv_z, frame.color_bgr.cols,
                                           frame.color_bgr.rows);
        if (cpixel) {
          BlendColor(
              frame.color_bgr.ptr<uint8_t>(cpixel->y) + 3 * static_cast<ptrdiff_t>(cpixel->x), v);
        }
      }
    }
  }
}

namespace {

// Voxels of a block and its +x/+y/+z neighbours, addressed by local coordinates in [0, 8].
struct Neighbourhood {
  const TsdfVolume::Block* blocks[8] = {};              // index dx + 2 dy + 4 dz
  int32_t index[8] = {-1, -1, -1, -1, -1, -1, -1, -1};  // their positions in the block list

  const TsdfVolume::Voxel* At(int x, int y, int z) const {
    constexpr int n = TsdfVolume::kBlockSize;
    const int dx = x >= n, dy = y >= n, dz = z >= n;
    const TsdfVolume::Block* b = blocks[dx + 2 * dy + 4 * dz];
    if (!b) return nullptr;
    return &b->voxels[((z - dz * n) * n + (y - dy * n)) * n + (x - dx * n)];
  }
};

}  // namespace

namespace {

// One block's marching-cubes vertices: one on each voxel edge (+x, +y, +z from a voxel) that the
// surface crosses.
struct BlockVertices {
  std::vector<int32_t> edge_vertex;  // kBlockVoxels * 3, -1 where none
  std::vector<Eigen::Vector3f> positions, colors;
};

bool Observed(const TsdfVolume::Voxel* v, float min_weight) { return v && v->weight >= min_weight; }

BlockVertices EdgeVertices(const TsdfVolume::Block& block, const Neighbourhood& h, float min_weight,
                           double voxel) {
  constexpr int n = TsdfVolume::kBlockSize;
  BlockVertices out;
  const Eigen::Vector3i origin = block.coord * n;
  for (int z = 0; z < n; ++z) {
    for (int y = 0; y < n; ++y) {
      for (int x = 0; x < n; ++x) {
        const TsdfVolume::Voxel* v = h.At(x, y, z);
        if (!Observed(v, min_weight)) continue;
        for (int axis = 0; axis < 3; ++axis) {
          const TsdfVolume::Voxel* w = h.At(x + (axis == 0), y + (axis == 1), z + (axis == 2));
          if (!Observed(w, min_weight) || (v->tsdf < 0) == (w->tsdf < 0)) continue;
          if (out.edge_vertex.empty())
            out.edge_vertex.assign(static_cast<size_t>(TsdfVolume::kBlockVoxels) * 3, -1);
          const float s = v->tsdf / (v->tsdf - w->tsdf);
          Eigen::Vector3f p = (origin + Eigen::Vector3i(x, y, z)).cast<float>();
          p[axis] += s;
          out.edge_vertex[((z * n + y) * n + x) * 3 + axis] =
              static_cast<int32_t>(out.positions.size());
          out.positions.push_back(p * static_cast<float>(voxel));
          const Eigen::Vector3f cv(v->r, v->g, v->b), cw(w->r, w->g, w->b);
          out.colors.push_back(((1 - s) * cv + s * cw) / 255.0f);
        }
      }
    }
  }
  return out;
}

// The marching-cubes case (one bit per corner inside the surface) of the cube at local (x, y, z),
// or -1 when a corner is unobserved.
int CubeCase(const Neighbourhood& h, int x, int y, int z, float min_weight) {
  int cube = 0;
  for (int c = 0; c < 8; ++c) {
    const TsdfVolume::Voxel* v = h.At(x + shift[c].x(), y + shift[c].y(), z + shift[c].z());
    if (!Observed(v, min_weight)) return -1;
    if (v->tsdf < 0) cube |= 1 << c;
  }
  return cube;
}

// Triangles (global vertex indices) from the case table of each cube of one block whose 8
// corners are observed.
std::vector<Eigen::Vector3i> CubeTriangles(const Neighbourhood& h,
                                           const std::vector<BlockVertices>& verts,
                                           const std::vector<int32_t>& vertex_offset,
                                           float min_weight) {
  constexpr int n = TsdfVolume::kBlockSize;
  // The vertex owned by the voxel at local (x, y, z) on `axis`, which may be a neighbour's.
  auto vertex_at = [&](int x, int y, int z, int axis) -> int32_t {
    const int dx = x >= n, dy = y >= n, dz = z >= n;
    const int32_t which = h.index[dx + 2 * dy + 4 * dz];
    if (which < 0) return -1;
    const size_t bi = static_cast<size_t>(which);
    const auto& ev = verts[bi].edge_vertex;
    if (ev.empty()) return -1;
    const int32_t local = ev[(((z - dz * n) * n + (y - dy * n)) * n + (x - dx * n)) * 3 + axis];
    return local < 0 ? -1 : local + vertex_offset[bi];
  };
  std::vector<Eigen::Vector3i> tris;
  for (int z = 0; z < n; ++z) {
    for (int y = 0; y < n; ++y) {
      for (int x = 0; x < n; ++x) {
        const int cube = CubeCase(h, x, y, z, min_weight);
        if (cube < 0 || edge_table[cube] == 0) continue;
        for (int k = 0; k < 16 && tri_table[cube][k] >= 0; k += 3) {
          Eigen::Vector3i tri;
          bool ok = true;
          for (int j = 0; j < 3; ++j) {
            const Eigen::Vector4i& e = edge_shift[tri_table[cube][k + j]];
            tri[j] = vertex_at(x + e[0], y + e[1], z + e[2], e[3]);
            ok = ok && tri[j] >= 0;
          }
          // The table winds triangles clockwise seen from the positive (free-space) side.
          if (ok) tris.emplace_back(tri[0], tri[2], tri[1]);
        }
      }
    }
  }
  return tris;
}

// The blocks' vertices and triangles concatenated into one mesh, with vertex normals.
Mesh AssembleMesh(const std::vector<BlockVertices>& verts,
                  const std::vector<int32_t>& vertex_offset,
                  const std::vector<std::vector<Eigen::Vector3i>>& tris) {
  const size_t num = verts.size();
  Mesh mesh;
  mesh.vertices.resize(vertex_offset[num]);
  mesh.colors.resize(vertex_offset[num]);
  std::vector<size_t> tri_offset(num + 1, 0);
  for (size_t i = 0; i < num; ++i) tri_offset[i + 1] = tri_offset[i] + tris[i].size();
  mesh.triangles.resize(tri_offset[num]);
  tbb::parallel_for(size_t{0}, num, [&](size_t i) {
    std::copy(verts[i].positions.begin(), verts[i].positions.end(),
              mesh.vertices.begin() + vertex_offset[i]);
    std::copy(verts[i].colors.begin(), verts[i].colors.end(),
              mesh.colors.begin() + vertex_offset[i]);
    std::copy(tris[i].begin(), tris[i].end(), mesh.triangles.begin() + tri_offset[i]);
  });
  mesh.ComputeVertexNormals();
  return mesh;
}

}  // namespace

Mesh TsdfVolume::ExtractMesh(float min_weight) const {
  const size_t num = blocks_.size();
  std::vector<Neighbourhood> hoods(num);
  tbb::parallel_for(size_t{0}, num, [&](size_t i) {
    for (int k = 0; k < 8; ++k) {
      const auto it =
          index_.find(Key(blocks_[i]->coord + Eigen::Vector3i(k & 1, (k >> 1) & 1, k >> 2)));
      if (it == index_.end()) continue;
      hoods[i].index[k] = it->second;
      hoods[i].blocks[k] = blocks_[it->second].get();
    }
  });
  std::vector<BlockVertices> verts(num);
  tbb::parallel_for(size_t{0}, num, [&](size_t i) {
    verts[i] = EdgeVertices(*blocks_[i], hoods[i], min_weight, options_.voxel_size);
  });
  std::vector<int32_t> vertex_offset(num + 1, 0);
  for (size_t i = 0; i < num; ++i)
    vertex_offset[i + 1] = vertex_offset[i] + static_cast<int32_t>(verts[i].positions.size());
  std::vector<std::vector<Eigen::Vector3i>> tris(num);
  tbb::parallel_for(size_t{0}, num, [&](size_t i) {
    tris[i] = CubeTriangles(hoods[i], verts, vertex_offset, min_weight);
  });
  return AssembleMesh(verts, vertex_offset, tris);
}

}  // namespace scenelabel

// A sparse truncated signed distance volume (voxel blocks in a hash map) fused from depth frames at
// the depth camera's own resolution, coloured from the colour frame through its own intrinsics, and
// meshed with marching cubes of our own (never Open3D's VoxelBlockGrid extraction, which aborts
// at random on Debian 12).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <opencv2/core.hpp>
#include <unordered_map>
#include <vector>

#include "scenelabel/geometry/mesh.h"
#include "scenelabel/geometry/pinhole_camera.h"
#include "scenelabel/geometry/rigid3d.h"

namespace scenelabel {

struct TsdfOptions {
  double voxel_size = 0.01;        // metres
  double truncation_voxels = 4.0;  // truncation distance = truncation_voxels * voxel_size
  // How far behind the observed surface a voxel is still updated, in voxels (0: the truncation
  // distance). Shorter keeps a thin object thin: with a symmetric band, the views from one side
  // mark the space just outside the other side as inside the object.
  double behind_voxels = 0.0;
  double min_depth = 0.1;  // metres; depth outside [min_depth, max_depth] is ignored
  double max_depth = 3.0;
  float max_weight = 128.0f;  // a running average over at most this many observations
  int allocation_stride = 2;  // every n-th depth pixel (in rows and columns) allocates blocks
  // When not empty, only blocks meeting these bounds (world frame) are allocated and fused.
  Eigen::AlignedBox3d bounds;

  void Validate() const;  // throws OptionError naming the field
  // The band behind the surface in voxels, with 0 resolved to the truncation.
  double BehindVoxels() const { return behind_voxels > 0 ? behind_voxels : truncation_voxels; }
};

// Whether `behind` is a valid TsdfOptions::behind_voxels for the truncation (both in voxels): 0,
// or within [1, truncation_voxels].
bool ValidBehindVoxels(double behind, double truncation_voxels);
constexpr const char* kBehindVoxelsRange = "0 (the truncation) or voxels in [1, the truncation]";

class TsdfVolume {
 public:
  static constexpr int kBlockSize = 8;  // voxels per block edge
  static constexpr int kBlockVoxels = kBlockSize * kBlockSize * kBlockSize;

  explicit TsdfVolume(const TsdfOptions& options);
  ~TsdfVolume();
  TsdfVolume(const TsdfVolume&) = delete;
  TsdfVolume& operator=(const TsdfVolume&) = delete;

  // Fuses one frame. `depth_m`: CV_32FC1 metres (0 = invalid) seen by `depth_camera`;
  // `color_bgr`: CV_8UC3 seen by `color_camera` (same pose, may be empty). Uses all cores.
  void Integrate(const cv::Mat& depth_m, const PinholeCamera& depth_camera,
                 const cv::Mat& color_bgr, const PinholeCamera& color_camera,
                 const Rigid3d& world_from_camera);

  // Marching cubes over voxels observed at least `min_weight` times. Vertices carry colours and
  // normals (pointing into free space); vertices on shared cube edges are shared.
  Mesh ExtractMesh(float min_weight = 1.0f) const;

  size_t num_blocks() const { return blocks_.size(); }
  size_t MemoryBytes() const;
  const TsdfOptions& options() const { return options_; }

  // Signed distance (metres, truncated) and weight at the voxel nearest to `point`; weight 0 when
  // unobserved. For tests and diagnostics.
  std::pair<float, float> Sample(const Eigen::Vector3d& point) const;

  struct Voxel {
    float tsdf = 1.0f;  // signed distance / truncation, in [-1, 1]; positive in free space
    float weight = 0.0f;
    uint8_t r = 0, g = 0, b = 0;
    uint8_t color_weight = 0;
  };
  struct Block {
    Eigen::Vector3i coord;  // block index; voxel (x, y, z) of it sits at (coord * 8 + xyz) * voxel
    Voxel voxels[kBlockVoxels];
  };

 private:
  struct Frame;  // one frame's images, cameras and pose, as Integrate's steps share them

  static uint64_t Key(const Eigen::Vector3i& coord);
  static Eigen::Vector3i CoordOfKey(uint64_t key);
  const Block* FindBlock(const Eigen::Vector3i& coord) const;
  // Integrate's steps: the keys of the blocks the truncation band around each measured point
  // touches, those blocks (allocated where new), and each voxel of a block updated.
  std::vector<uint64_t> BandBlockKeys(const Frame& frame) const;
  std::vector<Block*> AllocateBlocks(const std::vector<uint64_t>& keys);
  void UpdateBlock(const Frame& frame, Block* block) const;

  TsdfOptions options_;
  std::vector<std::unique_ptr<Block>> blocks_;
  std::unordered_map<uint64_t, int32_t> index_;
};

}  // namespace scenelabel

// Pairwise registration of RGB-D frames: Open3D's multi-scale RGB-D odometry (hybrid photometric
// + geometric term) for colour frames, point-to-plane ICP for depth-only frames, and a depth
// check that scores any relative pose. Open3D types stay inside registration.cc.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <opencv2/core.hpp>
#include <vector>

#include "scenelabel/geometry/pinhole_camera.h"
#include "scenelabel/geometry/rigid3d.h"

namespace scenelabel {

using Matrix6d = Eigen::Matrix<double, 6, 6>;

enum class RegistrationMethod { kHybrid, kGeometric };
const char* RegistrationMethodName(RegistrationMethod method);

// One frame at the working resolution used for registration.
struct RgbdFrame {
  cv::Mat depth;  // CV_32FC1 metres, 0 = invalid
  cv::Mat gray;   // CV_32FC1 in [0, 1], same size as depth; empty for depth-only frames
  PinholeCamera camera;
};

struct RegistrationOptions {
  RegistrationMethod method = RegistrationMethod::kHybrid;
  double min_depth = 0.1;
  double max_depth = 3.0;
  double depth_diff_max = 0.07;               // metres: correspondence gate of the odometry
  std::vector<int> iterations = {20, 10, 5};  // per pyramid level, coarse to fine
  double icp_voxel = 0.02;                    // metres, finest ICP level
  double inlier_distance = 0.02;              // metres, for the depth check
  double smooth_sigma_m = 0.02;  // bilateral filter of the depth before registering (0 = off)

  void Validate() const;  // throws OptionError naming the field
};

// Depth check of a relative pose: source pixels moved into the target camera.
struct AlignmentStats {
  double overlap = 0.0;  // source pixels landing on valid target depth / valid source pixels
  double fitness = 0.0;  // of those, the fraction within inlier_distance of the target depth
  double rmse = 0.0;     // metres, over the inliers
  int inliers = 0;
};
// With `information`, also the point-to-point information of the inliers per inlier (Open3D
// order: rotation, then translation, in the target frame).
AlignmentStats MeasureAlignment(const RgbdFrame& source, const RgbdFrame& target,
                                const Rigid3d& target_from_source, double inlier_distance,
                                int stride = 2, Matrix6d* information = nullptr);

struct RegistrationResult {
  bool converged = false;
  Rigid3d target_from_source;
  // Information of the estimate per correspondence (Open3D order: rotation, then translation; in
  // the target frame): the point-to-point information of the depth check's inliers divided by
  // their number. Multiply by an assumed 1/sigma^2 to weight an edge.
  Matrix6d information = Matrix6d::Identity();
  AlignmentStats stats;
};

// A frame prepared once (image pyramids, point clouds) and registered against many others.
class RegistrationFrame {
 public:
  RegistrationFrame(const RgbdFrame& frame, const RegistrationOptions& options);
  ~RegistrationFrame();
  const RgbdFrame& frame() const { return frame_; }

 private:
  friend RegistrationResult Register(const RegistrationFrame&, const RegistrationFrame&,
                                     const Rigid3d&, const RegistrationOptions&);
  struct Impl;
  RgbdFrame frame_;
  std::shared_ptr<Impl> impl_;
};

// Refines `init` (target_from_source). Never throws on bad data: converged = false instead.
RegistrationResult Register(const RegistrationFrame& source, const RegistrationFrame& target,
                            const Rigid3d& init, const RegistrationOptions& options);

}  // namespace scenelabel

#include "scenelabel/recon/registration.h"

#include <open3d/camera/PinholeCameraIntrinsic.h>
#include <open3d/geometry/Image.h>
#include <open3d/geometry/KDTreeSearchParam.h>
#include <open3d/geometry/PointCloud.h>
#include <open3d/geometry/RGBDImage.h>
#include <open3d/pipelines/odometry/Odometry.h>
#include <open3d/pipelines/registration/GeneralizedICP.h>
#include <open3d/pipelines/registration/Registration.h>
#include <open3d/pipelines/registration/TransformationEstimation.h>
#include <open3d/utility/Logging.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <opencv2/imgproc.hpp>

#include "scenelabel/util/error.h"

namespace scenelabel {

namespace o3d = open3d;

const char* RegistrationMethodName(RegistrationMethod method) {
  return method == RegistrationMethod::kHybrid ? "rgbd-hybrid" : "icp";
}

AlignmentStats MeasureAlignment(const RgbdFrame& source, const RgbdFrame& target,
                                const Rigid3d& target_from_source, double inlier_distance,
                                int stride, Matrix6d* information) {
  AlignmentStats stats;
  Matrix6d info = Matrix6d::Zero();
  const Eigen::Matrix3d R = target_from_source.rotation.toRotationMatrix();
  const Eigen::Vector3d t = target_from_source.translation;
  const PinholeCamera& sc = source.camera;
  const PinholeCamera& tc = target.camera;
  long valid = 0, overlap = 0, inliers = 0;
  double sum_sq = 0.0;
  for (int row = 0; row < source.depth.rows; row += stride) {
    const float* d = source.depth.ptr<float>(row);
    for (int col = 0; col < source.depth.cols; col += stride) {
      if (!(d[col] > 0)) continue;
      ++valid;
      const Eigen::Vector3d p = R * sc.Unproject({double(col), double(row)}, d[col]) + t;
      if (p.z() <= 0.05) continue;
      const Eigen::Vector2d uv = tc.Project(p);
      const int u = static_cast<int>(std::lround(uv.x()));
      const int v = static_cast<int>(std::lround(uv.y()));
      if (u < 0 || v < 0 || u >= target.depth.cols || v >= target.depth.rows) continue;
      const float dt = target.depth.ptr<float>(v)[u];
      if (!(dt > 0)) continue;
      ++overlap;
      const double r = dt - p.z();
      if (std::abs(r) < inlier_distance) {
        ++inliers;
        sum_sq += r * r;
        if (information) {
          // Point-to-point information of a small motion [rotation, translation] applied in the
          // target frame: J = [-[p]x, I].
          Eigen::Matrix<double, 3, 6> J;
          J << 0, p.z(), -p.y(), 1, 0, 0,  //
              -p.z(), 0, p.x(), 0, 1, 0,   //
              p.y(), -p.x(), 0, 0, 0, 1;
          info.noalias() += J.transpose() * J;
        }
      }
    }
  }
  stats.overlap = valid > 0 ? double(overlap) / valid : 0.0;
  stats.fitness = overlap > 0 ? double(inliers) / overlap : 0.0;
  stats.rmse = inliers > 0 ? std::sqrt(sum_sq / inliers) : 0.0;
  stats.inliers = static_cast<int>(inliers);
  if (information)
    *information = inliers > 0 ? Matrix6d(info / double(inliers)) : Matrix6d::Identity();
  return stats;
}

namespace {

o3d::geometry::Image ToOpen3D(const cv::Mat& mat) {
  SL_CHECK(mat.type() == CV_32FC1);
  o3d::geometry::Image image;
  image.Prepare(mat.cols, mat.rows, 1, 4);
  for (int row = 0; row < mat.rows; ++row) {
    std::memcpy(image.data_.data() + static_cast<size_t>(row) * mat.cols * 4, mat.ptr(row),
                static_cast<size_t>(mat.cols) * 4);
  }
  return image;
}

o3d::camera::PinholeCameraIntrinsic ToOpen3D(const PinholeCamera& c) {
  return o3d::camera::PinholeCameraIntrinsic(c.width, c.height, c.fx, c.fy, c.cx, c.cy);
}

std::shared_ptr<o3d::geometry::PointCloud> CloudFromDepth(const RgbdFrame& frame, double voxel,
                                                          double max_depth) {
  auto cloud = std::make_shared<o3d::geometry::PointCloud>();
  for (int row = 0; row < frame.depth.rows; ++row) {
    const float* d = frame.depth.ptr<float>(row);
    for (int col = 0; col < frame.depth.cols; ++col) {
      if (d[col] > 0 && d[col] <= max_depth)
        cloud->points_.push_back(frame.camera.Unproject({double(col), double(row)}, d[col]));
    }
  }
  cloud = cloud->VoxelDownSample(voxel);
  cloud->EstimateNormals(o3d::geometry::KDTreeSearchParamHybrid(voxel * 3, 30));
  cloud->OrientNormalsTowardsCameraLocation(Eigen::Vector3d::Zero());
  return cloud;
}

Rigid3d ToRigid(const Eigen::Matrix4d& m) { return Rigid3d::FromMatrix(m); }

}  // namespace

void RegistrationOptions::Validate() const {
  if (!(min_depth >= 0)) throw OptionError("min_depth", "metres >= 0");
  if (!(max_depth > min_depth && max_depth <= 20))
    throw OptionError("max_depth", "metres in (min_depth, 20]");
  if (!(depth_diff_max > 0 && depth_diff_max <= 1))
    throw OptionError("depth_diff_max", "metres in (0, 1]");
  if (iterations.empty() || iterations.size() > 8)
    throw OptionError("iterations", "1..8 pyramid levels");
  for (int n : iterations)
    if (n < 0 || n > 1000) throw OptionError("iterations", "0..1000 iterations per level");
  if (!(icp_voxel > 0 && icp_voxel <= 1)) throw OptionError("icp_voxel", "metres in (0, 1]");
  if (!(inlier_distance > 0 && inlier_distance <= 1))
    throw OptionError("inlier_distance", "metres in (0, 1]");
  if (!(smooth_sigma_m >= 0 && smooth_sigma_m <= 1))
    throw OptionError("smooth_sigma_m", "metres in 0..1");
}

struct RegistrationFrame::Impl {
  std::shared_ptr<o3d::geometry::RGBDImage> rgbd;
  std::vector<std::shared_ptr<o3d::geometry::PointCloud>> clouds;  // coarse to fine
  std::vector<double> voxels;
};

RegistrationFrame::RegistrationFrame(const RgbdFrame& input, const RegistrationOptions& options)
    : frame_(input), impl_(std::make_shared<Impl>()) {
  options.Validate();
  o3d::utility::SetVerbosityLevel(o3d::utility::VerbosityLevel::Error);
  SL_CHECK(input.depth.type() == CV_32FC1);
  RgbdFrame frame = input;
  if (options.smooth_sigma_m > 0) {
    // Depth noise in the source points biases least-squares registration towards too little
    // motion (errors in variables); an edge-preserving filter removes most of it.
    frame.depth = cv::Mat();
    cv::bilateralFilter(input.depth, frame.depth, 5, options.smooth_sigma_m, 2.0);
    frame.depth.setTo(0.0f, input.depth <= 0);
  }
  if (options.method == RegistrationMethod::kHybrid) {
    SL_CHECK(!frame.gray.empty() && frame.gray.size() == frame.depth.size());
    impl_->rgbd =
        std::make_shared<o3d::geometry::RGBDImage>(ToOpen3D(frame.gray), ToOpen3D(frame.depth));
  }
  // Point clouds for ICP (depth-only frames).
  if (options.method == RegistrationMethod::kHybrid) return;
  for (double scale : {4.0, 2.0, 1.0}) {
    impl_->voxels.push_back(options.icp_voxel * scale);
    impl_->clouds.push_back(CloudFromDepth(frame, options.icp_voxel * scale, options.max_depth));
  }
}

RegistrationFrame::~RegistrationFrame() = default;

namespace {

// The source points that `transform` puts inside the target's view, on or near its depth. ICP
// would match the others (seen by the source only) to the target's border and pull the estimate
// towards too little motion.
std::shared_ptr<o3d::geometry::PointCloud> InTargetView(const o3d::geometry::PointCloud& source,
                                                        const RgbdFrame& target,
                                                        const Eigen::Matrix4d& transform,
                                                        double gate) {
  std::vector<size_t> keep;
  const PinholeCamera& c = target.camera;
  for (size_t k = 0; k < source.points_.size(); ++k) {
    const Eigen::Vector3d q =
        transform.topLeftCorner<3, 3>() * source.points_[k] + transform.topRightCorner<3, 1>();
    if (q.z() <= 0.05) continue;
    const Eigen::Vector2d uv = c.Project(q);
    const int u = static_cast<int>(std::lround(uv.x())), v = static_cast<int>(std::lround(uv.y()));
    if (u < 2 || v < 2 || u >= c.width - 2 || v >= c.height - 2) continue;
    const float d = target.depth.at<float>(v, u);
    if (d > 0 && std::abs(d - q.z()) < gate) keep.push_back(k);
  }
  return source.SelectByIndex(keep);
}

// ICP from `transform`, coarse to fine: point-to-plane, then generalized ICP.
bool RefineIcp(const std::vector<std::shared_ptr<o3d::geometry::PointCloud>>& sc,
               const std::vector<std::shared_ptr<o3d::geometry::PointCloud>>& tc,
               const std::vector<double>& voxels, const RgbdFrame& target,
               Eigen::Matrix4d* transform) {
  for (size_t level = 0; level < sc.size(); ++level) {
    const auto source = InTargetView(*sc[level], target, *transform, 0.1);
    if (source->points_.size() < 30 || tc[level]->points_.size() < 30) return false;
    // The finest level uses generalized ICP (plane-to-plane, noise in both clouds): it removes
    // most of the shrinking bias that point-to-plane ICP has on noisy depth.
    const bool gicp = level + 1 == sc.size();
    const auto r =
        gicp ? o3d::pipelines::registration::RegistrationGeneralizedICP(
                   *source, *tc[level], voxels[level] * 1.5, *transform,
                   o3d::pipelines::registration::TransformationEstimationForGeneralizedICP(),
                   o3d::pipelines::registration::ICPConvergenceCriteria(1e-7, 1e-7, 30))
             : o3d::pipelines::registration::RegistrationICP(
                   *source, *tc[level], voxels[level] * 1.5, *transform,
                   o3d::pipelines::registration::TransformationEstimationPointToPlane(),
                   o3d::pipelines::registration::ICPConvergenceCriteria(1e-7, 1e-7, 30));
    if (!r.transformation_.allFinite() || r.fitness_ <= 0) return false;
    *transform = r.transformation_;
  }
  return true;
}

}  // namespace

RegistrationResult Register(const RegistrationFrame& source, const RegistrationFrame& target,
                            const Rigid3d& init, const RegistrationOptions& options) {
  RegistrationResult result;
  result.target_from_source = init;
  const auto& sc = source.impl_->clouds;
  const auto& tc = target.impl_->clouds;
  Eigen::Matrix4d transform = init.ToMatrix();
  if (options.method == RegistrationMethod::kHybrid) {
    SL_CHECK(source.impl_->rgbd && target.impl_->rgbd);
    // Open3D's multi-scale RGB-D odometry (photometric + projective geometric term); it returns
    // the motion that maps source points into the target frame. On noisy depth it is far more
    // accurate than nearest-neighbour ICP, whose estimates shrink (see docs/architecture.md).
    const o3d::pipelines::odometry::OdometryOption option(
        options.iterations, options.depth_diff_max, options.min_depth, options.max_depth);
    const auto [ok, odometry, info] = o3d::pipelines::odometry::ComputeRGBDOdometry(
        *source.impl_->rgbd, *target.impl_->rgbd, ToOpen3D(source.frame().camera), transform,
        o3d::pipelines::odometry::RGBDOdometryJacobianFromHybridTerm(), option);
    if (!ok || !odometry.allFinite()) return result;
    transform = odometry;
  } else {
    SL_CHECK(!sc.empty() && sc.size() == tc.size());
    if (!RefineIcp(sc, tc, source.impl_->voxels, target.frame(), &transform)) return result;
  }
  result.target_from_source = ToRigid(transform);
  result.converged = true;
  result.stats = MeasureAlignment(source.frame(), target.frame(), result.target_from_source,
                                  options.inlier_distance, 2, &result.information);
  return result;
}

}  // namespace scenelabel

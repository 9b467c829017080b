#include "scenelabel/recon/features.h"

#include <cmath>
#include <cstdio>
#include <opencv2/calib3d.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

namespace scenelabel {

Features ComputeFeatures(const RgbdFrame& frame) {
  Features f;
  if (frame.gray.empty()) return f;
  cv::Mat gray8;
  frame.gray.convertTo(gray8, CV_8UC1, 255.0);
  // Twice the working size: ORB needs more pixels than registration does.
  cv::Mat big;
  cv::resize(gray8, big, cv::Size(gray8.cols * 2, gray8.rows * 2), 0, 0, cv::INTER_LINEAR);
  auto orb = cv::ORB::create(800, 1.2f, 6, 15, 0, 2, cv::ORB::HARRIS_SCORE, 15, 12);
  std::vector<cv::KeyPoint> keypoints;
  cv::Mat descriptors;
  orb->detectAndCompute(big, cv::noArray(), keypoints, descriptors);
  for (size_t k = 0; k < keypoints.size(); ++k) {
    const double u = (keypoints[k].pt.x + 0.5) / 2.0 - 0.5;
    const double v = (keypoints[k].pt.y + 0.5) / 2.0 - 0.5;
    const int col = static_cast<int>(std::lround(u)), row = static_cast<int>(std::lround(v));
    if (col < 0 || row < 0 || col >= frame.depth.cols || row >= frame.depth.rows) continue;
    const float z = frame.depth.at<float>(row, col);
    const Eigen::Vector3d p = frame.camera.Unproject({u, v}, z > 0 ? z : 0.0);
    f.pixels.emplace_back(static_cast<float>(u), static_cast<float>(v));
    f.points.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()), z > 0 ? z : 0.f);
    f.descriptors.push_back(descriptors.row(static_cast<int>(k)));
  }
  return f;
}

std::optional<Rigid3d> FeaturePose(const Features& source, const Features& target,
                                   const PinholeCamera& target_camera, int* matches_out) {
  const PinholeCamera& camera = target_camera;
  *matches_out = 0;
  if (source.descriptors.rows < 20 || target.descriptors.rows < 20) return std::nullopt;
  cv::BFMatcher matcher(cv::NORM_HAMMING);
  std::vector<std::vector<cv::DMatch>> knn;
  matcher.knnMatch(source.descriptors, target.descriptors, knn, 2);
  std::vector<cv::Point3f> object;
  std::vector<cv::Point2f> image;
  for (const auto& m : knn) {
    if (m.size() < 2 || m[0].distance > 0.8f * m[1].distance) continue;
    const cv::Point3f& p = source.points[m[0].queryIdx];
    if (p.z <= 0) continue;
    object.push_back(p);
    image.push_back(target.pixels[m[0].trainIdx]);
  }
  *matches_out = static_cast<int>(object.size());
  if (object.size() < 20) return std::nullopt;
  cv::Mat K = (cv::Mat_<double>(3, 3) << camera.fx, 0, camera.cx, 0, camera.fy, camera.cy, 0, 0, 1);
  cv::Mat rvec, tvec;
  std::vector<int> inliers;
  // Repeated texture leaves many wrong matches (a quarter right is common): minimal samples of
  // four (AP3P) and enough iterations to draw an all-inlier one.
  const bool ok = cv::solvePnPRansac(object, image, K, cv::noArray(), rvec, tvec, false, 3000, 2.0,
                                     0.999, inliers, cv::SOLVEPNP_AP3P);
  if (!ok || inliers.size() < 15) return std::nullopt;
  // The sample's pose, refined on all its inliers (Levenberg-Marquardt on reprojection error).
  std::vector<cv::Point3f> inlier_object;
  std::vector<cv::Point2f> inlier_image;
  for (const int i : inliers) {
    inlier_object.push_back(object[i]);
    inlier_image.push_back(image[i]);
  }
  cv::solvePnP(inlier_object, inlier_image, K, cv::noArray(), rvec, tvec, true,
               cv::SOLVEPNP_ITERATIVE);
  cv::Mat Rm;
  cv::Rodrigues(rvec, Rm);
  Eigen::Matrix3d R;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) R(r, c) = Rm.at<double>(r, c);
  return Rigid3d(Eigen::Quaterniond(R).normalized(),
                 Eigen::Vector3d(tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2)));
}

}  // namespace scenelabel

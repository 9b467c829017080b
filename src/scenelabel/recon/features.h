// ORB features of registration frames and a relative pose from them (PnP RANSAC on the source's
// depth-backprojected keypoints): the initial guess for loop closures that poses cannot give.
#pragma once

#include <opencv2/core.hpp>
#include <optional>
#include <vector>

#include "scenelabel/geometry/pinhole_camera.h"
#include "scenelabel/geometry/rigid3d.h"
#include "scenelabel/recon/registration.h"

namespace scenelabel {

struct Features {
  std::vector<cv::Point2f> pixels;  // in the frame's working image
  std::vector<cv::Point3f> points;  // in the camera frame; z = 0 where depth is missing
  cv::Mat descriptors;              // ORB, one row per keypoint
};

// ORB on the frame's grey image upsampled 2x (working frames are small); empty for depth-only.
Features ComputeFeatures(const RgbdFrame& frame);

// target_from_source from ratio-tested ORB matches and PnP RANSAC (EPnP, 2 px); nullopt with
// fewer than 20 matches with depth or 15 inliers. `matches_out` gets the number of matches.
std::optional<Rigid3d> FeaturePose(const Features& source, const Features& target,
                                   const PinholeCamera& target_camera, int* matches_out);

}  // namespace scenelabel

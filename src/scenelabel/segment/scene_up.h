// The scene's up where the capture has no gravity (RealSense, TUM, Redwood): the normal of the
// dominant support plane (the largest plane of the segmentation's support, scene_segments.h) that
// is near the first camera's up, turned to that side. Floors and table tops are the large
// horizontal planes a handheld scan sees most of; walls are ruled out by the camera's hint,
// since handheld cameras are held roughly upright. The world frame is never rotated: up is a
// direction in it, stored beside the mesh (scene/up.json, io/scene_layout.h).
#pragma once

#include <Eigen/Core>
#include <optional>

#include "scenelabel/segment/scene_segments.h"

namespace scenelabel {

struct UpEstimate {
  Eigen::Vector3d up = Eigen::Vector3d::UnitY();  // unit
  double plane_area_m2 = 0.0;                     // of the plane it came from
  double angle_to_hint_deg = 0.0;
};

// `hint`: the first camera's up in the world (unit); planes more than max_angle_deg from it do
// not count. Empty when there is no such plane (then keep the hint).
std::optional<UpEstimate> EstimateUp(const SurfaceGraph& graph, const SceneSegments& segments,
                                     const Eigen::Vector3d& hint, double max_angle_deg = 45.0);

}  // namespace scenelabel

// The scene's up where the capture has no gravity (RealSense, TUM, Redwood): the dominant
// direction of the support planes (scene_segments.h) near the first camera's up, turned to that
// side. Planes whose normals agree within 5 degrees form one direction (floor, table tops and
// shelves, each often in pieces), weighted by area; the direction with the most area wins, its
// normal the area-weighted mean. Floors and table tops are the horizontal planes a handheld scan
// sees most of; walls are ruled out by the camera's hint, since handheld cameras are held roughly
// upright (a camera looking down at a desk sees it 40-50 degrees from its own up). The world frame
// is never rotated: up is a direction in it, stored beside the mesh (scene/up.json,
// io/scene_layout.h).
#pragma once

#include <Eigen/Core>
#include <optional>

#include "scenelabel/segment/scene_segments.h"

namespace scenelabel {

struct UpEstimate {
  Eigen::Vector3d up = Eigen::Vector3d::UnitY();  // unit
  double plane_area_m2 = 0.0;                     // of the planes it came from
  int planes = 0;                                 // how many
  double angle_to_hint_deg = 0.0;
};

// `hint`: the first camera's up in the world (unit); planes more than max_angle_deg from it do
// not count. Empty when there is no such plane (then keep the hint).
std::optional<UpEstimate> EstimateUp(const SurfaceGraph& graph, const SceneSegments& segments,
                                     const Eigen::Vector3d& hint, double max_angle_deg = 60.0);

}  // namespace scenelabel

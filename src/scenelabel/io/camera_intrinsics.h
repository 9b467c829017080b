// camera_intrinsics.json of a scene folder (FORMATS.md §2), also Open3D's PinholeCameraIntrinsic
// JSON (the same keys without the depth fields).
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "scenelabel/geometry/pinhole_camera.h"

namespace scenelabel {

struct CameraIntrinsics {
  PinholeCamera color;  // intrinsics of the colour images, at width x height
  int depth_width = 0;  // 0 when the file does not say
  int depth_height = 0;
  double depth_scale = 1000.0;  // depth value / depth_scale = metres
  std::string depth_format = "Z16";
  double fps = 0.0;              // 0 when unknown
  std::string camera_model;      // optional, e.g. "pinhole"
  std::string distortion_model;  // optional
  std::vector<double> distortion_coefficients;
  nlohmann::json extra = nlohmann::json::object();  // unknown keys, kept on rewrite

  // The depth camera: the colour camera scaled to the depth size (same optics, ARKit-style).
  PinholeCamera DepthCamera() const;
};

// Reads and validates (matrix of 9 finite numbers, column-major, positive focal lengths, sizes
// positive, principal point inside the image). Throws InputError naming the file and field.
CameraIntrinsics ReadCameraIntrinsics(const std::filesystem::path& path);
CameraIntrinsics ParseCameraIntrinsics(const nlohmann::json& json,
                                       const std::filesystem::path& path);
nlohmann::json CameraIntrinsicsToJson(const CameraIntrinsics& intrinsics);
void WriteCameraIntrinsics(const std::filesystem::path& path, const CameraIntrinsics& intrinsics);

}  // namespace scenelabel

// Small pieces the format writers share.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "scenelabel/export/exporter.h"

namespace scenelabel {

// Puts a frame's colour image at `target`: a hard link where the file system allows, else a
// copy; a black JPEG of the colour size for a depth-only scene (no colour path).
void PlaceImage(const ExportScene& scene, const ExportFrame& frame,
                const std::filesystem::path& target);

// "<scene>_<stem>", the file name (without extension) of a frame in flat image folders.
std::string FlatFrameName(const ExportScene& scene, const ExportFrame& frame);

// [x, y, width, height] of a pixel box.
nlohmann::json Xywh(const PixelBox& box);
std::vector<double> RowMajor(const Eigen::Matrix3d& m);
// A YAML single-quoted scalar.
std::string YamlQuote(const std::string& s);

}  // namespace scenelabel

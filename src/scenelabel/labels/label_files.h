// The per-frame label files of FORMATS.md §4, written from FrameLabels into a labels folder:
// instance/<stem>.png (uint16, k + 1), semantic/<stem>.png (uint8, class_id + 1),
// bbox_2d/<stem>.csv, bbox_3d/<stem>.csv, keypoints/<stem>.csv; and labels/instances.json.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "scenelabel/io/annotations.h"
#include "scenelabel/labels/frame_labeler.h"

namespace scenelabel {

// Column headers (the first six columns of bbox_2d are fixed by FORMATS.md; ours follow).
inline constexpr const char* kBbox2dHeader =
    "instance,class_id,x_min,y_min,x_max,y_max,amodal_x_min,amodal_y_min,amodal_x_max,"
    "amodal_y_max,visible_pixels,visible_fraction,truncated";
inline constexpr const char* kKeypointsHeader = "index,class_id,u,v,depth,visible";
inline constexpr const char* kRectanglesHeader = "index,class_id,u0,v0,u1,v1,u2,v2,u3,v3";
std::string Bbox3dHeader();  // instance,class_id,x,y,z,qx,qy,qz,qw,dx,dy,dz,u0,v0,...,u7,v7

// Writes the five files of one frame under `labels_dir` (its sub-folders must exist), and
// rectangles/<stem>.csv when the annotations have rectangles.
void WriteFrameLabelFiles(const std::filesystem::path& labels_dir, const std::string& stem,
                          const FrameLabels& labels, const Annotations& annotations);

// instances.json: for each box, its instance value (k + 1), class_id, class name (from metadata,
// empty when unknown) and annotation index.
void WriteInstancesJson(const std::filesystem::path& path, const Annotations& annotations,
                        const DatasetMetadata& metadata);

// The frame stems of a labels folder (its instance/*.png), sorted.
std::vector<std::string> LabelledStems(const std::filesystem::path& labels_dir);

// One row of bbox_2d/<stem>.csv, read back (for tests, eval and export).
struct Bbox2dRow {
  int instance = 0;
  int class_id = 0;
  PixelBox visible;
  PixelBox amodal;
  long long visible_pixels = 0;
  double visible_fraction = 0.0;
  bool truncated = false;
};
// Throws InputError naming the file and line when the header or a field is wrong.
std::vector<Bbox2dRow> ReadBbox2dCsv(const std::filesystem::path& path);

struct Bbox3dRow {
  int instance = 0;
  int class_id = 0;
  Rigid3d camera_from_box;
  Eigen::Vector3d dimensions = Eigen::Vector3d::Zero();
  std::array<Eigen::Vector2d, 8> corners;  // NaN where the corner is behind the camera
};
std::vector<Bbox3dRow> ReadBbox3dCsv(const std::filesystem::path& path);

struct KeypointRow {
  int index = 0;
  int class_id = 0;
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();
  double depth = 0.0;
  bool visible = false;
};
std::vector<KeypointRow> ReadKeypointsCsv(const std::filesystem::path& path);

}  // namespace scenelabel

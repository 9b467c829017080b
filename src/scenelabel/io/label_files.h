// Readers of the label files that `scenelabel label` writes (FORMATS.md §4): the per-frame CSVs,
// the list of labelled frames, and labels/instances.json (the reports are read in io/reports.h).
// Export, eval, preview and the tests read labels only through these. The writers are in
// labels/label_files.h.
#pragma once

#include <Eigen/Core>
#include <array>
#include <filesystem>
#include <string>
#include <vector>

#include "scenelabel/geometry/pixel_box.h"
#include "scenelabel/geometry/rigid3d.h"

namespace scenelabel {

// Column headers (the first six columns of bbox_2d are fixed by FORMATS.md; ours follow).
inline constexpr const char* kBbox2dHeader =
    "instance,class_id,x_min,y_min,x_max,y_max,amodal_x_min,amodal_y_min,amodal_x_max,"
    "amodal_y_max,visible_pixels,visible_fraction,truncated";
inline constexpr const char* kKeypointsHeader = "index,class_id,u,v,depth,visible";
inline constexpr const char* kRectanglesHeader = "index,class_id,u0,v0,u1,v1,u2,v2,u3,v3";
std::string Bbox3dHeader();  // instance,class_id,x,y,z,qx,qy,qz,qw,dx,dy,dz,u0,v0,...,u7,v7

// A labelled frame: its file stem (zero-padded frame number) and the frame number.
struct LabelledFrame {
  std::string stem;
  int frame = 0;
};

// The frames of a labels folder (its instance/*.png), sorted. Throws InputError naming the
// folder when it is missing, and the file when a name is not a frame number.
std::vector<LabelledFrame> LabelledFrames(const std::filesystem::path& labels_dir);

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

// One entry of labels/instances.json.
struct LabelInstance {
  int value = 0;  // its pixel value in instance/*.png (box index + 1)
  int class_id = 0;
  std::string class_name;      // empty when metadata.json has no name for it
  int annotation_index = 0;    // index in annotations.json's bounding_boxes
  std::vector<int> keypoints;  // annotation keypoint indices that belong to this box, in order
};
// Throws InputError naming the file and field; "expected the labels of `scenelabel label`"
// when it is missing.
std::vector<LabelInstance> ReadInstancesJson(const std::filesystem::path& path);

}  // namespace scenelabel

// The writers of the label files of FORMATS.md §4, from FrameLabels into a labels folder
// (io/scene_layout.h: LabelsLayout names them): instance/<stem>.png (uint16, k + 1),
// semantic/<stem>.png (uint8, class_id + 1), bbox_2d/<stem>.csv, bbox_3d/<stem>.csv,
// keypoints/<stem>.csv, rectangles/<stem>.csv; labels/instances.json and each box's own
// geometry in objects/. Their readers are in io/label_files.h.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "scenelabel/io/annotations.h"
#include "scenelabel/io/label_files.h"
#include "scenelabel/io/scene_layout.h"
#include "scenelabel/labels/frame_labeler.h"

namespace scenelabel {

// Writes the files of one frame (the sub-folders of labels.FrameDirs() must exist), with
// rectangles/<stem>.csv when the annotations have rectangles.
void WriteFrameLabelFiles(const LabelsLayout& labels, const std::string& stem,
                          const FrameLabels& frame, const Annotations& annotations);

// For each annotation keypoint, the box it belongs to: the smallest box that contains it, -1
// for none. Per box, the keypoint indices in order.
std::vector<std::vector<int>> KeypointsPerBox(const Annotations& annotations);

// instances.json: for each box, its instance value (k + 1), class_id, class name (from metadata,
// empty when unknown), annotation index and the indices of its keypoints.
void WriteInstancesJson(const std::filesystem::path& path, const Annotations& annotations,
                        const DatasetMetadata& metadata);

// objects/<k>.ply: the triangles box k owns (those whose centroid lies in the box), in the box
// frame, metres. Boxes that own no triangle get no file.
void WriteObjectMeshes(const LabelsLayout& labels, const LabelMesh& mesh,
                       const Annotations& annotations);

}  // namespace scenelabel

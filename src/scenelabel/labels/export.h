// `scenelabel export`: a labelled dataset (scenes with labels/ from `scenelabel label`) as the
// files training code reads. Formats:
//   coco      annotations/instances_<split>.json (RLE masks, bbox, area, keypoints) + images/<split>/
//   yolo      ultralytics detection: images/<split>/, labels/<split>/*.txt, dataset.yaml
//   yolo-seg  the same with polygons from the masks
//   bop       <split>/<scene id>/scene_camera.json, scene_gt.json, scene_gt_info.json, rgb/,
//             mask_visib/ (BOP 6D pose layout; cam_t_m2c in mm, the box frame is the model frame)
//   semantic  <split>/images/ and <split>/masks/ (uint8 PNG, class_id + 1, 0 = background)
// Every format writes export_report.json: counts per class and split, skipped frames and why.
// The output folder is staged and renamed into place; a non-empty one is refused unless
// overwrite is set.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace scenelabel {

enum class ExportFormat { kCoco, kYolo, kYoloSeg, kBop, kSemantic };

// "coco", "yolo", "yolo-seg", "bop", "semantic"; throws InputError naming --format otherwise.
ExportFormat ParseExportFormat(const std::string& name);
const char* ExportFormatName(ExportFormat format);

struct ExportOptions {
  ExportFormat format = ExportFormat::kCoco;
  std::filesystem::path out;
  std::vector<std::string> val_scenes;  // scene folder names that go to the val split
  double val_fraction = 0.0;            // else this fraction of the scenes (the last ones by name)
  int every = 1;                        // every n-th labelled frame of each scene
  double min_visible_fraction = 0.0;    // objects less visible than this are left out
  bool overwrite = false;

  void Validate() const;
};

struct ExportResult {
  int scenes = 0;
  int images = 0;
  long long objects = 0;
  long long skipped_objects = 0;
  int skipped_frames = 0;
  double seconds = 0.0;
};

// `dataset`: a labelled scene folder or a folder of them.
ExportResult ExportDataset(const std::filesystem::path& dataset, const ExportOptions& options);

}  // namespace scenelabel

// `scenelabel export`: a labelled dataset (scenes with labels/ from `scenelabel label`) as the
// files training code reads, in one of the formats of registry.h (coco, yolo, yolo-seg,
// yolo-pose, bop, semantic; docs/formats.md describes each layout).
//
// Reads, per scene, only what the scene layout names: labels/ (frames, instances.json,
// label_report.json, objects/), camera_intrinsics.json, the colour (and, for BOP, depth) frames
// and the dataset's metadata.json for class names. Every format writes export_report.json:
// counts per class and split, skipped frames and why. The output folder is staged and renamed
// into place; a non-empty one is refused unless overwrite is set.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace scenelabel {

struct ExportOptions {
  std::string format = "coco";  // a name from registry.h
  std::filesystem::path out;
  std::vector<std::string> scenes;      // the scenes to export, by folder name; empty = all
  std::vector<std::string> val_scenes;  // scene folder names that go to the val split
  double val_fraction = 0.0;            // else this fraction of the scenes (the last ones by name)
  int every = 1;                        // every n-th labelled frame of each scene
  double min_visible_fraction = 0.0;    // objects less visible than this are left out
  bool overwrite = false;

  void Validate() const;  // throws OptionError naming the field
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
ExportResult ExportLabelledDataset(const std::filesystem::path& dataset,
                                   const ExportOptions& options);

}  // namespace scenelabel

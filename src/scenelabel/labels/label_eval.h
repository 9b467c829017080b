// `scenelabel eval labels`: mask IoU and 2D box IoU of a scene's labels against ground truth,
// per class (mean and standard deviation, as Table I of the Stray paper).
//
// Ground truth is either a folder of instance PNGs named like the colour frames (uint16 or uint8,
// 0 = background, one value per object; synth writes ground_truth/instance/) or a folder of
// LabelMe JSON files (one per frame, polygons labelled with class names).
//
// Instance PNGs: each ground-truth value is matched once, over the whole sequence, to the label
// instance it overlaps most (greedy on total IoU), so the values need not agree. LabelMe: each
// polygon is matched within its frame to the unused label instance of the same class name that
// overlaps it most. A ground-truth object with no match, or absent from a frame's labels,
// scores 0 there. Objects with fewer than min_pixels ground-truth pixels in a frame are skipped.
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace scenelabel {

struct LabelEvalOptions {
  std::filesystem::path gt_instances;  // folder of instance PNGs, or
  std::filesystem::path labelme;       // folder of LabelMe JSON files
  long long min_pixels = 500;
  // Score the labels' amodal 2D boxes (bbox_2d's amodal columns) instead of the visible mask's
  // bounds: the paper's boxes, which ignore occlusion.
  bool amodal_boxes = false;

  void Validate() const;  // throws OptionError naming the field
};

struct ClassScore {
  std::string name;
  int class_id = -1;
  int samples = 0;  // (frame, object) pairs
  double mask_iou_mean = 0, mask_iou_std = 0;
  double box_iou_mean = 0, box_iou_std = 0;
};

// One ground-truth object (instance PNGs): its value there, its class, the label instance value
// it was matched to over the sequence (-1: none), its frames and mean IoUs.
struct ObjectScore {
  int gt_value = 0, class_id = -1, label_value = -1;
  int samples = 0;
  double mask_iou_mean = 0, box_iou_mean = 0;
};

struct LabelEvalResult {
  int frames = 0;
  std::vector<ClassScore> classes;   // by class id
  std::vector<ObjectScore> objects;  // by ground-truth value; empty for LabelMe ground truth
  ClassScore all;                    // every sample
  double mean_of_classes_mask = 0;   // mean over classes of the class means
  double mean_of_classes_box = 0;
};

// Compares <scene>/labels with the ground truth. Throws InputError naming the file when the
// labels or ground truth are missing, unreadable or of another size.
LabelEvalResult EvaluateLabels(const std::filesystem::path& scene, const LabelEvalOptions& options);

// The table as text (one line per class, then the mean).
std::string FormatLabelTable(const LabelEvalResult& result);

}  // namespace scenelabel

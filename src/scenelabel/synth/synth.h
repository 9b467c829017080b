// `scenelabel synth`: a synthetic Stray Scanner capture with exact ground truth.
//
// <out>/rgb.mp4, depth/, confidence/, camera_matrix.csv, odometry.csv, imu.csv   (the capture)
// <out>/annotations.json, metadata.json       (loose user-like boxes and the class list)
// <out>/ground_truth/frames.csv               (true poses, same frame as odometry.csv)
// <out>/ground_truth/boxes.json               (tight true boxes, annotations.json format)
// <out>/ground_truth/instance/<frame>.png     (uint16 instance masks at colour resolution)
// <out>/ground_truth/scene.ply                (the true scene mesh, scene frame)
// <out>/ground_truth/distractors.json        (clutter: the unannotated furniture's true boxes)
// <out>/ground_truth/synth.json               (options and drift statistics)
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

namespace scenelabel {

// What the capture shows. `simple`: five kinds of objects standing apart on the floor, exact
// loose boxes a few centimetres larger, gentle drift (the generator of the first releases).
// `clutter`: the paper's eight categories, six to eight objects standing close together (touching,
// stacked, side by side, on a table or a shelf, in an open container, against a wall) among
// unannotated furniture; user boxes as people draw them (-5 %..+20 % per axis, off-centre, yaw
// off by up to 10 degrees, overlapping where objects are close); ARKit-like odometry (scale
// error, yaw drift, a wandering velocity bias, relocalisation jumps); exposure changes and motion
// blur in the colour.
enum class SynthPreset { kSimple, kClutter };

struct SynthOptions {
  uint64_t seed = 0;
  int frames = 300;
  SynthPreset preset = SynthPreset::kSimple;
  // The clutter preset's arrangement: "auto" (from the seed: consecutive seeds cycle through all)
  // or a ClutterModeName ("touching", "side-by-side", "stacked", "table", "shelf", "container",
  // "wall"; "thin-pole", the thin-part benchmark's single 1.5 cm pole, is chosen by name only).
  std::string layout = "auto";
  int objects = 0;     // 0: the preset's (simple 5, clutter 6..8); else 1..12
  double noise = 1.0;  // scales depth noise and odometry drift; 0 = exact data
  int color_width = 1920;
  int color_height = 1440;
  int depth_width = 256;
  int depth_height = 192;
  double fps = 30.0;
  double path_length_m = 4.5;  // length of the walk around the objects
  int crf = 20;                // HEVC quality (x265 CRF)
  bool force = false;          // replace an existing output folder

  // Throws InputError naming the option when a value is out of range.
  void Validate() const;  // throws OptionError naming the field
};

struct SynthResult {
  double odometry_ate_m = 0.0;  // RMSE of odometry positions against the true ones
  double path_length_m = 0.0;
  double seconds = 0.0;
};

// Writes the capture into `out` (built beside it and renamed into place). Deterministic for a seed.
SynthResult WriteSynthCapture(const std::filesystem::path& out, const SynthOptions& options);

}  // namespace scenelabel

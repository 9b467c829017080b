// `scenelabel synth`: a synthetic Stray Scanner capture with exact ground truth.
//
// <out>/rgb.mp4, depth/, confidence/, camera_matrix.csv, odometry.csv, imu.csv   (the capture)
// <out>/annotations.json, metadata.json       (loose user-like boxes and the class list)
// <out>/ground_truth/frames.csv               (true poses, same frame as odometry.csv)
// <out>/ground_truth/boxes.json               (tight true boxes, annotations.json format)
// <out>/ground_truth/instance/<frame>.png     (uint16 instance masks at colour resolution)
// <out>/ground_truth/scene.ply                (the true scene mesh, scene frame)
// <out>/ground_truth/synth.json               (options and drift statistics)
#pragma once

#include <cstdint>
#include <filesystem>

namespace scenelabel {

struct SynthOptions {
  uint64_t seed = 0;
  int frames = 300;
  int objects = 5;     // 1..12; the first five are one of each class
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

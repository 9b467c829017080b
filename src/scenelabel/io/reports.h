// What later stages read from the reports earlier stages write: integrate_report.json's per-frame
// fitness (for `label`) and label_report.json's dropped frames (for `export`).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace scenelabel {

// The per-frame fitness of integrate_report.json, one per frames.csv row: -1 for a frame
// integrate did not fuse, 1 for a fused frame it did not score. Empty when there is no report.
// Throws InputError naming the file when the report is malformed or has another frame count
// (a malformed report must not silently switch the fitness filter off).
std::vector<double> ReadFrameFitness(const std::filesystem::path& integrate_report, int num_frames);

// A frame `label` left out, and why.
struct DroppedFrame {
  int frame = 0;
  std::string reason;
};
// Empty when there is no report; throws InputError naming the file when it is malformed.
std::vector<DroppedFrame> ReadDroppedFrames(const std::filesystem::path& label_report);

}  // namespace scenelabel

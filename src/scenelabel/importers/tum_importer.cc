// TUM RGB-D sequences: rgb.txt, depth.txt (timestamp filename), groundtruth.txt, depth factor 5000.
#include <algorithm>
#include <cmath>
#include <map>

#include "scenelabel/importers/frame_pairs.h"
#include "scenelabel/importers/importers_internal.h"
#include "scenelabel/importers/scene_writer.h"
#include "scenelabel/io/image_io.h"
#include "scenelabel/util/error.h"
#include "scenelabel/util/log.h"
#include "scenelabel/util/text.h"

namespace scenelabel {
namespace fs = std::filesystem;
namespace {

struct Stamped {
  double timestamp = 0;
  fs::path file;
};

std::vector<Stamped> ReadFileList(const fs::path& list) {
  std::vector<Stamped> out;
  const std::vector<std::string> lines = SplitLines(ReadTextFile(list));
  for (size_t i = 0; i < lines.size(); ++i) {
    const std::string_view line = Trim(lines[i]);
    if (line.empty() || line.front() == '#') continue;
    const std::vector<std::string> fields = SplitWhitespace(line);
    const auto t = fields.size() == 2 ? ParseDouble(fields[0]) : std::nullopt;
    if (!t) {
      throw InputError(list.string(), "line " + std::to_string(i + 1),
                       "expected 'timestamp filename', got '" + std::string(line) + "'");
    }
    out.push_back({*t, list.parent_path() / fields[1]});
  }
  return out;
}

// TUM's associate.py: candidate pairs within max_difference, taken greedily by time difference,
// each image used once; returned in colour-time order.
std::vector<std::pair<Stamped, Stamped>> Associate(const std::vector<Stamped>& rgb,
                                                   const std::vector<Stamped>& depth,
                                                   double max_difference) {
  struct Candidate {
    double difference;
    size_t a, b;
  };
  std::vector<Candidate> candidates;
  for (size_t i = 0; i < rgb.size(); ++i) {
    const auto it = std::lower_bound(depth.begin(), depth.end(), rgb[i].timestamp - max_difference,
                                     [](const Stamped& s, double t) { return s.timestamp < t; });
    for (auto j = it; j != depth.end() && j->timestamp <= rgb[i].timestamp + max_difference; ++j) {
      candidates.push_back(
          {std::abs(j->timestamp - rgb[i].timestamp), i, static_cast<size_t>(j - depth.begin())});
    }
  }
  std::sort(candidates.begin(), candidates.end(),
            [](const Candidate& x, const Candidate& y) { return x.difference < y.difference; });
  std::vector<bool> used_a(rgb.size()), used_b(depth.size());
  std::map<size_t, size_t> chosen;
  for (const Candidate& c : candidates) {
    if (used_a[c.a] || used_b[c.b]) continue;
    used_a[c.a] = used_b[c.b] = true;
    chosen[c.a] = c.b;
  }
  std::vector<std::pair<Stamped, Stamped>> pairs;
  pairs.reserve(chosen.size());
  for (const auto& [a, b] : chosen) pairs.emplace_back(rgb[a], depth[b]);
  return pairs;
}

PinholeCamera TumPreset(const std::string& preset) {
  PinholeCamera c;
  c.width = 640;
  c.height = 480;
  if (preset == "fr1") {
    c.fx = 517.3, c.fy = 516.5, c.cx = 318.6, c.cy = 255.3;
  } else if (preset == "fr2") {
    c.fx = 520.9, c.fy = 521.0, c.cx = 325.1, c.cy = 249.7;
  } else {
    c.fx = 535.4, c.fy = 539.2, c.cx = 320.1, c.cy = 247.6;
  }
  return c;
}

std::string PresetFromName(const fs::path& capture) {
  std::string name = fs::absolute(capture).lexically_normal().string();
  std::transform(name.begin(), name.end(), name.begin(), ::tolower);
  for (const char* p : {"fr1", "fr2", "fr3"}) {
    const std::string long_name = std::string("freiburg") + p[2];
    if (name.find(p) != std::string::npos || name.find(long_name) != std::string::npos) return p;
  }
  return "";
}

}  // namespace

bool LooksLikeTum(const fs::path& capture) {
  return fs::exists(capture / "rgb.txt") && fs::exists(capture / "depth.txt");
}

ImportResult ImportTum(const fs::path& capture, const fs::path& target,
                       const ImportOptions& options) {
  const std::vector<Stamped> rgb = ReadFileList(capture / "rgb.txt");
  const std::vector<Stamped> depth = ReadFileList(capture / "depth.txt");
  const auto pairs = Associate(rgb, depth, 0.02);
  std::vector<std::pair<Stamped, Stamped>> present;
  for (const auto& p : pairs) {
    if (fs::exists(p.first.file) && fs::exists(p.second.file)) present.push_back(p);
  }
  if (present.empty()) {
    throw InputError((capture / "rgb.txt").string(), "",
                     "expected colour/depth pairs whose files exist, found none of " +
                         std::to_string(pairs.size()) + " associated pairs");
  }
  if (present.size() < pairs.size()) {
    LogWarning(capture.string() + ": rgb.txt/depth.txt associate " + std::to_string(pairs.size()) +
               " pairs, " + std::to_string(present.size()) +
               " have both files present; importing those");
  }

  std::vector<StampedPose> ground_truth;
  const fs::path gt_path = capture / "groundtruth.txt";
  if (fs::exists(gt_path)) ground_truth = ReadTumTrajectory(gt_path);

  FramePairImport input;
  input.info.source_format = "tum";
  input.info.source_path = fs::absolute(capture).string();
  input.depth_to_mm = 1000.0 / 5000.0;
  input.has_poses = !ground_truth.empty();
  input.poses_are_ground_truth = true;
  const cv::Size size = ReadImageSize(present.front().first.file);
  if (!options.intrinsics.empty()) {
    input.color_camera = ReadIntrinsicsFile(options.intrinsics, size.width, size.height);
  } else {
    const std::string preset =
        options.tum_preset.empty() ? PresetFromName(capture) : options.tum_preset;
    if (preset.empty()) {
      throw InputError(capture.string(), "",
                       "expected --tum-preset fr1|fr2|fr3 or --intrinsics FILE (the folder name "
                       "does not say which Freiburg camera recorded it)");
    }
    input.color_camera = TumPreset(preset).Scaled(size.width, size.height);
    input.info.extra["tum_preset"] = preset;
  }
  input.depth_camera = input.color_camera;  // TUM depth is registered to colour
  int dropped = 0;
  for (const auto& [color, depth_file] : present) {
    FramePair pair;
    pair.record.frame = static_cast<int>(input.frames.size() + dropped);
    pair.record.timestamp = color.timestamp;
    pair.color = color.file;
    pair.depth = depth_file.file;
    if (input.has_poses) {
      const auto pose = InterpolatePose(ground_truth, color.timestamp, 0.1);
      if (!pose) {
        ++dropped;
        continue;
      }
      pair.record.world_from_camera = *pose;
    }
    input.frames.push_back(pair);
  }
  if (dropped > 0) {
    LogWarning(gt_path.string() + ": " + std::to_string(dropped) +
               " frames lie outside the ground-truth time span and were dropped");
  }
  // Frame indices count imported pairs from 0.
  for (size_t i = 0; i < input.frames.size(); ++i)
    input.frames[i].record.frame = static_cast<int>(i);
  if (input.frames.size() >= 2) {
    input.fps = (input.frames.size() - 1) /
                (input.frames.back().record.timestamp - input.frames.front().record.timestamp);
  }
  return WriteFramePairs(input, target, options);
}

}  // namespace scenelabel

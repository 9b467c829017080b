#include "scenelabel/io/reports.h"

#include <nlohmann/json.hpp>

#include "scenelabel/io/json_util.h"
#include "scenelabel/util/error.h"

namespace scenelabel {
namespace fs = std::filesystem;

std::vector<double> ReadFrameFitness(const fs::path& report, int num_frames) {
  if (!fs::exists(report)) return {};
  const nlohmann::json j = ReadJsonFile(report);
  const nlohmann::json& per_frame = RequireField(j, "per_frame", report);
  if (!per_frame.is_array() || static_cast<int>(per_frame.size()) != num_frames) {
    throw InputError(report.string(), "field 'per_frame'",
                     "expected an array of " + std::to_string(num_frames) +
                         " entries (one per row of frames.csv), got " + DescribeJson(per_frame));
  }
  std::vector<double> fitness;
  fitness.reserve(per_frame.size());
  for (size_t i = 0; i < per_frame.size(); ++i) {
    const std::string field = "per_frame[" + std::to_string(i) + "]";
    const nlohmann::json& f = per_frame[i];
    if (!f.is_object())
      throw InputError(report.string(), "field '" + field + "'", "expected an object");
    const auto used = f.find("used");
    if (used != f.end() && !used->is_boolean())
      throw InputError(report.string(), "field '" + field + ".used'", "expected true or false");
    if (used != f.end() && !used->get<bool>()) {
      fitness.push_back(-1.0);
      continue;
    }
    const auto score = f.find("fitness");
    fitness.push_back(score == f.end() ? 1.0 : RequireNumber(*score, field + ".fitness", report));
  }
  return fitness;
}

std::vector<DroppedFrame> ReadDroppedFrames(const fs::path& report) {
  if (!fs::exists(report)) return {};
  const nlohmann::json j = ReadJsonFile(report);
  const nlohmann::json& frames = RequireField(j, "frames", report);
  const nlohmann::json& dropped = RequireField(frames, "dropped_frames", report);
  if (!dropped.is_array())
    throw InputError(report.string(), "field 'dropped_frames'",
                     "expected an array, got " + DescribeJson(dropped));
  std::vector<DroppedFrame> out;
  for (const nlohmann::json& d : dropped) {
    DroppedFrame f;
    f.frame = RequireInt(RequireField(d, "frame", report), "frame", report);
    const nlohmann::json& reason = RequireField(d, "reason", report);
    if (!reason.is_string())
      throw InputError(report.string(), "field 'reason'", "expected a string");
    f.reason = reason.get<std::string>();
    out.push_back(f);
  }
  return out;
}

}  // namespace scenelabel

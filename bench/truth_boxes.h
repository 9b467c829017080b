// The true boxes of a synthetic scene as the fit and proposal benchmarks score against them:
// ground_truth/boxes.json with its `round` flags (a solid of revolution about up, whose box yaw
// is arbitrary: every yaw's box is equally tight, so it is scored at the yaw of the box it is
// compared with). Captures from before the flags were written count every box as not round.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <vector>

#include "scenelabel/io/annotations.h"
#include "scenelabel/io/json_util.h"

namespace scenelabel {

struct TruthBoxes {
  Annotations annotations;
  std::vector<char> round;  // one per box
};

inline TruthBoxes ReadTruthBoxes(const std::filesystem::path& path) {
  TruthBoxes truth;
  const nlohmann::json json = ReadJsonFile(path);
  truth.annotations = ParseAnnotations(json, path);
  truth.round.assign(truth.annotations.boxes.size(), 0);
  if (json.contains("round") && json["round"].size() == truth.round.size())
    for (size_t i = 0; i < truth.round.size(); ++i) truth.round[i] = json["round"][i].get<bool>();
  return truth;
}

// The true box as `box` should match it: a round object's turned to `box`'s yaw (both upright).
inline OrientedBox TruthFor(const OrientedBox& box, const OrientedBox& truth, bool round) {
  OrientedBox turned = truth;
  if (round) turned.rotation = box.rotation;
  return turned;
}

}  // namespace scenelabel

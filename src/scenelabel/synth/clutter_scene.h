// The clutter scenes of `synth --preset clutter`: six to eight objects of the paper's categories
// standing close together in one of several ways, with unannotated furniture that supports and
// occludes them. Built in the floor frame (y up, floor at y = 0, the objects around the origin).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "scenelabel/synth/synth_scene.h"

namespace scenelabel {

// How the objects stand. Every scene mixes them a little; the mode is what dominates.
enum class ClutterMode {
  kTouching,    // on the floor, each against a neighbour (0-5 mm apart)
  kSideBySide,  // on the floor, 1-4 cm apart
  kStacked,     // small objects on top of boxes and flat barriers
  kTable,       // several small objects on a table, the rest around it
  kShelf,       // small objects on the boards of an open shelf
  kContainer,   // small objects inside an open cardboard container
  kWall,        // against a wall, the camera on the open side
  kThinPole,    // one 1.5 cm pole alone, seen from 1.5 m (the thin-part benchmark; by name only)
  kNumModes
};

// The modes consecutive seeds cycle through: all but the thin pole.
constexpr int kNumSeededClutterModes = static_cast<int>(ClutterMode::kThinPole);

// "touching", "side-by-side", "stacked", "table", "shelf", "container", "wall", "thin-pole".
const char* ClutterModeName(ClutterMode mode);
std::optional<ClutterMode> FindClutterMode(const std::string& name);

struct ClutterWorldOptions {
  uint64_t seed = 0;
  int num_objects = 0;  // 0: six to eight, drawn from the seed; else 1..12
  // The mode; kNumModes picks one from the seed (seed % kNumSeededClutterModes, so consecutive
  // seeds cycle through all but the thin pole).
  ClutterMode mode = ClutterMode::kNumModes;
};

// The scene, with objects of ClutterClassNames() (class ids as there), their true boxes, the
// furniture as distractors, and the view the camera walk should take.
SynthWorld BuildClutterWorld(const ClutterWorldOptions& options);

}  // namespace scenelabel

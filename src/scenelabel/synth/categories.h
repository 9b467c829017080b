// The objects of the clutter scenes: the paper's eight categories (barrier, shoe, pillow, scooter,
// box, food item, pole, bottle), each procedurally varied in shape and size, and the unannotated
// furniture that supports and occludes them (table, shelf, chair, open container, bin).
#pragma once

#include <Eigen/Core>
#include <random>
#include <string>
#include <vector>

#include "scenelabel/geometry/mesh.h"
#include "scenelabel/synth/synth_scene.h"

namespace scenelabel {

// Class ids of the clutter scenes, in the order of ClutterClassNames().
enum ClutterClass : int {
  kBarrier = 0,
  kShoe,
  kPillow,
  kScooter,
  kBox,
  kFoodItem,
  kPole,
  kBottle,
  kNumClutterClasses
};

const std::vector<std::string>& ClutterClassNames();

// The size a class's objects have on average (x, y, z, metres): metadata.json's class size.
Eigen::Vector3d TypicalClutterSize(int class_id);

struct ModelPart {
  Mesh mesh;
  Material material;
};

// One object in its own frame: base on y = 0, its tight box centred on x = z = 0.
struct SynthModel {
  std::vector<ModelPart> parts;
  Eigen::Vector3f size = Eigen::Vector3f::Zero();  // the tight box's full extents
  std::string variant;                             // "a-frame", "can", "table" ...
  bool flat_top = false;  // its top face (at size.y) can carry another object
  // A solid of revolution about its up axis (a pole, a bottle, a can): every yaw of its box is
  // equally tight, so the true box's yaw carries no information.
  bool round = false;
  // Levels something can stand on inside or on the model (tables: the top; shelves: each board;
  // open containers: the inner floor), with the half extents (x, z) of the free area there.
  std::vector<float> support_heights;
  Eigen::Vector2f support_half = Eigen::Vector2f::Zero();
};

// An object of the class, drawn from its family of shapes.
SynthModel BuildClutterObject(int class_id, std::mt19937_64& rng);

// A bare pole of the given diameter and height (metres), metal-coloured: the thin-part benchmark's.
SynthModel ThinPole(float diameter, float height, std::mt19937_64& rng);

enum class Furniture { kTable, kShelf, kChair, kOpenContainer, kBin, kCabinet };
const char* FurnitureName(Furniture kind);
SynthModel BuildFurniture(Furniture kind, std::mt19937_64& rng);

}  // namespace scenelabel

// The synthetic world of `scenelabel synth`: a textured room with objects of several shapes on
// its floor. Built in a floor frame (y up, floor at y = 0, objects around the origin).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "scenelabel/geometry/mesh.h"
#include "scenelabel/geometry/oriented_box.h"

namespace scenelabel {

// Surface appearance: base colour modulated by a procedural pattern.
struct Material {
  Eigen::Vector3f base_color = Eigen::Vector3f(0.6f, 0.6f, 0.6f);  // RGB in [0, 1]
  Eigen::Vector3f second_color = Eigen::Vector3f(0.4f, 0.4f, 0.4f);
  float pattern_scale = 10.0f;  // cycles per metre
  int pattern = 0;              // 0 = value noise, 1 = stripes, 2 = checker + noise
};

struct SynthSurface {
  Mesh mesh;  // in the floor frame
  Material material;
  int instance = 0;  // 0 = background (room), k = k-th object (1-based)
};

struct SynthObject {
  std::string class_name;
  int class_id = 0;
  OrientedBox true_box;  // tight box in the floor frame, gravity-aligned
  bool round = false;    // a solid of revolution about up: true_box's yaw is arbitrary
};

// Where the camera walks: an arc around `center` (floor frame x, z), looking at objects around
// `target_height`. A scene against a wall keeps the arc on the open side: centred on the
// direction `arc_center` (radians, as in MakeHandheldTrajectory) and at most `max_sweep` wide.
struct SynthView {
  Eigen::Vector2f center = Eigen::Vector2f::Zero();
  float radius = 1.35f;
  float target_height = 0.25f;
  float arc_center = 0.0f;
  float max_sweep = 0.0f;  // 0: any sweep, starting anywhere
};

struct SynthWorld {
  std::vector<SynthSurface> surfaces;  // room parts first, then one surface per object
  std::vector<SynthObject> objects;    // objects[k - 1] belongs to surfaces with instance k
  // Unannotated furniture and clutter the scene placed (true boxes, class_name = what it is);
  // their surfaces have instance 0.
  std::vector<SynthObject> distractors;
  std::string layout = "simple";  // how the objects stand (clutter scenes: the clutter mode)
  SynthView view;
  float room_half_size = 2.5f;
  float room_height = 2.6f;
};

// A random surface appearance (colours, pattern and its scale).
Material RandomMaterial(std::mt19937_64& rng);

// The object classes synth draws from, in class_id order.
const std::vector<std::string>& SynthClassNames();

struct SynthWorldOptions {
  uint64_t seed = 0;
  int num_objects = 5;  // one per class first, then classes drawn at random
};

SynthWorld BuildSynthWorld(const SynthWorldOptions& options);

// The shaded colour of a surface point (floor frame) with normal n, as 8-bit RGB in [0, 255].
Eigen::Vector3f ShadeSurface(const Material& material, const Eigen::Vector3f& point,
                             const Eigen::Vector3f& normal);

}  // namespace scenelabel

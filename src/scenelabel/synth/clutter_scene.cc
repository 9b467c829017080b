#include "scenelabel/synth/clutter_scene.h"

#include <algorithm>
#include <cmath>
#include <deque>
#include <random>

#include "scenelabel/synth/categories.h"
#include "scenelabel/synth/shapes.h"
#include "scenelabel/util/error.h"

namespace scenelabel {
namespace {

using Vec2 = Eigen::Vector2f;
using Vec3 = Eigen::Vector3f;
constexpr float kPi = static_cast<float>(M_PI);

// A gravity-aligned box's trace on the floor: centre (x, z), yaw about +y, half extents (x, z).
struct Footprint {
  Vec2 center = Vec2::Zero();
  float yaw = 0;
  Vec2 half = Vec2::Zero();

  // The footprint's axes in (x, z): the model's x axis and z axis turned by yaw about +y.
  Vec2 AxisX() const { return {std::cos(yaw), -std::sin(yaw)}; }
  Vec2 AxisZ() const { return {std::sin(yaw), std::cos(yaw)}; }
  float Radius(const Vec2& n) const {
    return half.x() * std::abs(AxisX().dot(n)) + half.y() * std::abs(AxisZ().dot(n));
  }
};

// Whether the two footprints come closer than `gap` (separating axis test).
bool Overlap(const Footprint& a, const Footprint& b, float gap) {
  const Vec2 d = b.center - a.center;
  for (const Vec2& n : {a.AxisX(), a.AxisZ(), b.AxisX(), b.AxisZ()}) {
    if (std::abs(d.dot(n)) >= a.Radius(n) + b.Radius(n) + gap) return false;
  }
  return true;
}

// Something standing in the scene: its footprint and the heights it spans.
struct Placed {
  Footprint footprint;
  float bottom = 0, top = 0;
  int object = -1;     // index of the annotated object, or -1
  int furniture = -1;  // index of the furniture, or -1
  const SynthModel* model = nullptr;
};

Rigid3d PoseOf(const Footprint& f, float bottom) {
  return Rigid3d(Eigen::Quaterniond(Eigen::AngleAxisd(f.yaw, Eigen::Vector3d::UnitY())),
                 Eigen::Vector3d(f.center.x(), bottom, f.center.y()));
}

class ClutterBuilder {
 public:
  explicit ClutterBuilder(const ClutterWorldOptions& options)
      : options_(options), rng_(options.seed * 6364136223846793005ULL + 1442695040888963407ULL) {
    mode_ = options.mode == ClutterMode::kNumModes
                ? static_cast<ClutterMode>(options.seed % kNumSeededClutterModes)
                : options.mode;
  }

  SynthWorld Build() {
    world_.layout = ClutterModeName(mode_);
    if (mode_ == ClutterMode::kThinPole) return BuildThinPole();
    ChooseObjects();
    AddRoom();
    AddCentralFurniture();
    PlaceOnFurniture();
    PlaceAgainstWall();
    PlaceOnFloor();
    PlaceStacked();
    AddDistractors();
    Emit();
    ChooseView();
    for (SynthSurface& s : world_.surfaces) s.mesh.ComputeVertexNormals();
    return std::move(world_);
  }

 private:
  float U(float lo, float hi) { return std::uniform_real_distribution<float>(lo, hi)(rng_); }
  bool Chance(float p) { return U(0, 1) < p; }

  // One pole of 1.5 cm diameter and 1 m, alone in the middle of the room, with no base to stand
  // on; the camera walks around it at 1.5 m, looking at its middle.
  SynthWorld BuildThinPole() {
    models_.push_back(ThinPole(0.015f, 1.0f, rng_));
    class_ids_.push_back(kPole);
    placed_object_.assign(1, false);
    object_pose_.resize(1);
    AddRoom();
    Footprint f;
    f.yaw = U(0, kPi);
    f.half = Vec2(models_[0].size.x() / 2, models_[0].size.z() / 2);
    PlaceObject(0, f, 0.0f);
    Emit();
    world_.view.center = Vec2::Zero();
    world_.view.radius = 1.5f;
    world_.view.target_height = 0.5f;
    for (SynthSurface& s : world_.surfaces) s.mesh.ComputeVertexNormals();
    return std::move(world_);
  }

  // Six to eight objects: distinct categories first (all eight over a few scenes), then a second
  // food item or bottle.
  void ChooseObjects() {
    int count = options_.num_objects > 0 ? options_.num_objects : 6 + static_cast<int>(rng_() % 3);
    std::vector<int> classes(kNumClutterClasses);
    for (int c = 0; c < kNumClutterClasses; ++c) classes[c] = c;
    std::shuffle(classes.begin(), classes.end(), rng_);
    for (int k = 0; k < count; ++k) {
      const int class_id = k < kNumClutterClasses ? classes[k]
                           : Chance(0.5f)         ? static_cast<int>(kFoodItem)
                                                  : static_cast<int>(kBottle);
      models_.push_back(BuildClutterObject(class_id, rng_));
      class_ids_.push_back(class_id);
    }
    placed_object_.assign(count, false);
    object_pose_.resize(count);
  }

  void AddRoom() {
    const float h = world_.room_height;
    // Against a wall: the back wall stands just behind the objects.
    float z0 = -2.4f, z1 = 2.4f;
    if (mode_ == ClutterMode::kWall) {
      wall_z_ = -U(0.35f, 0.5f);
      z0 = wall_z_;
      z1 = z0 + 4.6f;
    }
    const float x0 = -2.4f, x1 = 2.4f;
    auto quad = [](const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d) {
      Mesh m;
      m.vertices = {a, b, c, d};
      m.triangles = {{0, 1, 2}, {0, 2, 3}};
      return m;
    };
    Material floor = RandomMaterial(rng_);
    floor.pattern = 2;
    floor.pattern_scale = U(3, 6);
    world_.surfaces.push_back({quad({x0, 0, z0}, {x0, 0, z1}, {x1, 0, z1}, {x1, 0, z0}), floor, 0});
    const Vec3 corners[4] = {{x0, 0, z0}, {x1, 0, z0}, {x1, 0, z1}, {x0, 0, z1}};
    for (int k = 0; k < 4; ++k) {
      Material wall = RandomMaterial(rng_);
      wall.base_color = 0.5f * wall.base_color + Vec3(0.35f, 0.35f, 0.35f);
      const Vec3 a = corners[k], b = corners[(k + 1) % 4], up(0, h, 0);
      world_.surfaces.push_back({quad(b, a, a + up, b + up), wall, 0});
    }
    Material ceiling;
    ceiling.base_color = Vec3(0.85f, 0.85f, 0.82f);
    ceiling.second_color = Vec3(0.7f, 0.7f, 0.7f);
    world_.surfaces.push_back(
        {quad({x0, h, z0}, {x1, h, z0}, {x1, h, z1}, {x0, h, z1}), ceiling, 0});
    room_lo_ = Vec2(x0, z0);
    room_hi_ = Vec2(x1, z1);
  }

  // The table, shelf or open container the mode puts objects on or in, near the middle.
  void AddCentralFurniture() {
    Furniture kind;
    if (mode_ == ClutterMode::kTable)
      kind = Furniture::kTable;
    else if (mode_ == ClutterMode::kShelf)
      kind = Furniture::kShelf;
    else if (mode_ == ClutterMode::kContainer)
      kind = Furniture::kOpenContainer;
    else
      return;
    furniture_.push_back(BuildFurniture(kind, rng_));
    furniture_kind_.push_back(kind);
    Footprint f;
    f.center = Vec2(U(-0.1f, 0.1f), U(-0.1f, 0.1f));
    f.yaw = U(0, 2 * kPi);
    f.half = Vec2(furniture_.back().size.x(), furniture_.back().size.z()) / 2;
    Add({f, 0, furniture_.back().size.y(), -1, static_cast<int>(furniture_.size()) - 1,
         &furniture_.back()});
    central_ = static_cast<int>(placed_.size()) - 1;
  }

  static bool Small(int class_id, const SynthModel& m) {
    if (class_id == kFoodItem || class_id == kBottle || class_id == kShoe) return true;
    return class_id == kBox && m.size.maxCoeff() < 0.32f;
  }

  // Small objects on the central furniture's support levels (table top, shelf boards, the
  // container's floor), touching or a few centimetres apart.
  void PlaceOnFurniture() {
    if (central_ < 0) return;
    const Placed host = placed_[central_];
    const SynthModel& model = *host.model;
    int wanted = mode_ == ClutterMode::kContainer ? 2 : 3;
    for (size_t k = 0; k < models_.size() && wanted > 0; ++k) {
      if (!Small(class_ids_[k], models_[k])) continue;
      const float level = model.support_heights[rng_() % model.support_heights.size()];
      const float clearance = mode_ == ClutterMode::kShelf ? 0.33f : 1.0f;
      if (models_[k].size.y() > clearance) continue;
      for (int attempt = 0; attempt < 100; ++attempt) {
        Footprint f;
        f.yaw = host.footprint.yaw + U(-0.3f, 0.3f) + (Chance(0.5f) ? kPi / 2 : 0);
        f.half = Vec2(models_[k].size.x(), models_[k].size.z()) / 2;
        const Vec2 local(U(-1, 1) * model.support_half.x(), U(-1, 1) * model.support_half.y());
        f.center = host.footprint.center + local.x() * host.footprint.AxisX() +
                   local.y() * host.footprint.AxisZ();
        if (!InsideArea(f, host.footprint, model.support_half)) continue;
        if (CollidesAt(f, level, level + models_[k].size.y(), 0.002f, central_)) continue;
        PlaceObject(static_cast<int>(k), f, level);
        --wanted;
        break;
      }
    }
  }

  static bool InsideArea(const Footprint& f, const Footprint& host, const Vec2& half) {
    const Vec2 d = f.center - host.center;
    return std::abs(d.dot(host.AxisX())) + f.Radius(host.AxisX()) <= half.x() &&
           std::abs(d.dot(host.AxisZ())) + f.Radius(host.AxisZ()) <= half.y();
  }

  // Against a wall: up to three floor objects with their backs 0-1 cm from it.
  void PlaceAgainstWall() {
    if (mode_ != ClutterMode::kWall) return;
    int wanted = 3;
    for (size_t k = 0; k < models_.size() && wanted > 0; ++k) {
      if (placed_object_[k]) continue;
      for (int attempt = 0; attempt < 60; ++attempt) {
        Footprint f;
        f.yaw = (Chance(0.5f) ? 0.0f : kPi / 2) + U(-0.05f, 0.05f);
        f.half = Vec2(models_[k].size.x(), models_[k].size.z()) / 2;
        const float depth = f.Radius(Vec2(0, 1));
        f.center = Vec2(U(-0.7f, 0.7f), wall_z_ + U(0.0f, 0.01f) + depth);
        if (CollidesAt(f, 0, models_[k].size.y(), 0.003f)) continue;
        PlaceObject(static_cast<int>(k), f, 0);
        --wanted;
        break;
      }
    }
  }

  float FloorGap() {
    switch (mode_) {
      case ClutterMode::kTouching:
        return U(0.0f, 0.005f);
      case ClutterMode::kSideBySide:
        return U(0.01f, 0.04f);
      default:
        return Chance(0.5f) ? U(0.0f, 0.01f) : U(0.01f, 0.08f);
    }
  }

  // The rest on the floor, each next to something already placed, `FloorGap` apart.
  void PlaceOnFloor() {
    const int stacked_wanted = mode_ == ClutterMode::kStacked ? 2 : (Chance(0.3f) ? 1 : 0);
    int stack_left = stacked_wanted;
    for (size_t k = 0; k < models_.size(); ++k) {
      if (placed_object_[k]) continue;
      if (stack_left > 0 && Small(class_ids_[k], models_[k]) && class_ids_[k] != kBox) {
        to_stack_.push_back(static_cast<int>(k));  // placed on top of something in PlaceStacked
        --stack_left;
        continue;
      }
      Footprint f;
      f.half = Vec2(models_[k].size.x(), models_[k].size.z()) / 2;
      if (!PlaceNextToSomething(&f, models_[k].size.y(), 0.85f)) PlaceAnywhere(&f, 1.1f);
      PlaceObject(static_cast<int>(k), f, 0);
    }
  }

  bool PlaceNextToSomething(Footprint* f, float height, float max_radius) {
    for (int attempt = 0; attempt < 300; ++attempt) {
      f->yaw = U(0, 2 * kPi);
      const float gap = FloorGap();
      if (placed_.empty()) {
        f->center = Vec2(U(-0.1f, 0.1f), U(-0.1f, 0.1f));
        return true;
      }
      const Placed& anchor = placed_[rng_() % placed_.size()];
      if (anchor.bottom > 0.01f) continue;
      const float a = U(0, 2 * kPi);
      const Vec2 dir(std::cos(a), std::sin(a));
      // The smallest distance along `dir` at which the footprint clears the anchor by `gap`.
      float lo = 0, hi = 3;
      for (int it = 0; it < 30; ++it) {
        f->center = anchor.footprint.center + 0.5f * (lo + hi) * dir;
        (Overlap(anchor.footprint, *f, gap) ? lo : hi) = 0.5f * (lo + hi);
      }
      f->center = anchor.footprint.center + hi * dir;
      if (f->center.norm() + f->half.maxCoeff() > max_radius) continue;
      if (!InsideRoom(*f)) continue;
      if (!CollidesAt(*f, 0, height, 0.0f)) return true;
    }
    return false;
  }

  void PlaceAnywhere(Footprint* f, float max_radius) {
    for (int attempt = 0; attempt < 2000; ++attempt) {
      f->yaw = U(0, 2 * kPi);
      f->center = Vec2(U(-max_radius, max_radius), U(-max_radius, max_radius));
      if (InsideRoom(*f) && !CollidesAt(*f, 0, 10.0f, 0.01f)) return;
    }
    SL_CHECK(false);  // a 5 m room always has room for a dozen objects
  }

  bool InsideRoom(const Footprint& f) const {
    const float rx = f.Radius(Vec2(1, 0)), rz = f.Radius(Vec2(0, 1));
    return f.center.x() - rx > room_lo_.x() + 0.02f && f.center.x() + rx < room_hi_.x() - 0.02f &&
           f.center.y() - rz > room_lo_.y() && f.center.y() + rz < room_hi_.y() - 0.02f;
  }

  // Small objects on top of a flat-topped floor object (a box, a concrete barrier).
  void PlaceStacked() {
    for (const int k : to_stack_) {
      bool done = false;
      for (int attempt = 0; attempt < 200 && !done; ++attempt) {
        const Placed& base = placed_[rng_() % placed_.size()];
        if (base.object < 0 || !base.model->flat_top || base.bottom > 0.01f) continue;
        Footprint f;
        f.yaw = base.footprint.yaw + U(-0.4f, 0.4f);
        f.half = Vec2(models_[k].size.x(), models_[k].size.z()) / 2;
        const Vec2 top_half(base.model->size.x() / 2, base.model->size.z() / 2);
        f.center = base.footprint.center + U(-0.6f, 0.6f) * top_half.x() * base.footprint.AxisX() +
                   U(-0.6f, 0.6f) * top_half.y() * base.footprint.AxisZ();
        if (!InsideArea(f, base.footprint, top_half)) continue;
        if (CollidesAt(f, base.top, base.top + models_[k].size.y(), 0.003f)) continue;
        PlaceObject(k, f, base.top);
        done = true;
      }
      if (!done) {  // nothing to stand on: the floor
        Footprint f;
        f.half = Vec2(models_[k].size.x(), models_[k].size.z()) / 2;
        if (!PlaceNextToSomething(&f, models_[k].size.y(), 0.85f)) PlaceAnywhere(&f, 1.1f);
        PlaceObject(k, f, 0);
      }
    }
  }

  // A chair beside the objects (it occludes some views), and a bin or a cabinet at the room's
  // edge, and a picture on a wall.
  void AddDistractors() {
    AddFurnitureNear(Furniture::kChair, U(0.05f, 0.3f));
    AddFurnitureNear(Chance(0.5f) ? Furniture::kBin : Furniture::kCabinet, U(0.4f, 0.9f));
    Mesh picture = MakeBoxAt({U(0.4f, 0.8f), U(0.3f, 0.6f), 0.03f}, Vec3::Zero());
    const float y = U(1.0f, 1.4f);
    if (mode_ == ClutterMode::kWall) {
      TransformMesh(Rigid3d(Eigen::Quaterniond::Identity(),
                            Eigen::Vector3d(U(-0.5f, 0.5f), y, wall_z_ + 0.015)),
                    &picture);
    } else {
      TransformMesh(
          Rigid3d(Eigen::Quaterniond(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitY())),
                  Eigen::Vector3d(room_lo_.x() + 0.015, y, U(-1.0f, 1.0f))),
          &picture);
    }
    world_.surfaces.push_back({picture, RandomMaterial(rng_), 0});
  }

  void AddFurnitureNear(Furniture kind, float gap) {
    furniture_.push_back(BuildFurniture(kind, rng_));
    furniture_kind_.push_back(kind);
    const SynthModel& model = furniture_.back();
    Footprint f;
    f.half = Vec2(model.size.x(), model.size.z()) / 2;
    for (int attempt = 0; attempt < 500; ++attempt) {
      f.yaw = U(0, 2 * kPi);
      const float a = U(0, 2 * kPi);
      f.center = (ClusterRadius() + gap + f.half.maxCoeff()) * Vec2(std::cos(a), std::sin(a));
      if (InsideRoom(f) && !CollidesAt(f, 0, model.size.y(), 0.02f)) {
        Add({f, 0, model.size.y(), -1, static_cast<int>(furniture_.size()) - 1, &model});
        return;
      }
    }
    furniture_.pop_back();  // no room for it
    furniture_kind_.pop_back();
  }

  float ClusterRadius() const {
    float r = 0;
    for (size_t i = 0; i < placed_.size(); ++i) {
      const Placed& p = placed_[i];
      if (p.object >= 0 || static_cast<int>(i) == central_)
        r = std::max(r, p.footprint.center.norm() + p.footprint.half.norm());
    }
    return r;
  }

  bool CollidesAt(const Footprint& f, float bottom, float top, float gap, int ignore = -1) const {
    for (size_t i = 0; i < placed_.size(); ++i) {
      const Placed& p = placed_[i];
      if (static_cast<int>(i) == ignore) continue;
      if (top <= p.bottom || bottom >= p.top) continue;
      // Furniture the object stands in or on counts only where its parts are: checked above by
      // `ignore`; anything else may not come closer than `gap`.
      if (Overlap(p.footprint, f, gap)) return true;
    }
    return false;
  }

  void Add(const Placed& p) { placed_.push_back(p); }

  void PlaceObject(int k, const Footprint& f, float bottom) {
    Add({f, bottom, bottom + models_[k].size.y(), k, -1, &models_[k]});
    placed_object_[k] = true;
    object_pose_[k] = PoseOf(f, bottom);
  }

  // The surfaces and true boxes, objects in the order they were chosen.
  void Emit() {
    for (size_t k = 0; k < models_.size(); ++k) {
      SL_CHECK(placed_object_[k]);
      SynthObject object;
      object.class_id = class_ids_[k];
      object.class_name = ClutterClassNames()[class_ids_[k]];
      object.true_box = BoxOf(models_[k], object_pose_[k]);
      object.round = models_[k].round;
      world_.objects.push_back(object);
      AddSurfaces(models_[k], object_pose_[k], static_cast<int>(k) + 1);
    }
    for (const Placed& p : placed_) {
      if (p.object >= 0) continue;
      const size_t f = static_cast<size_t>(p.furniture);
      const Rigid3d pose = PoseOf(p.footprint, p.bottom);
      SynthObject distractor;
      distractor.class_id = -1;
      distractor.class_name = FurnitureName(furniture_kind_[f]);
      distractor.true_box = BoxOf(*p.model, pose);
      world_.distractors.push_back(distractor);
      AddSurfaces(*p.model, pose, 0);
    }
  }

  static OrientedBox BoxOf(const SynthModel& model, const Rigid3d& pose) {
    OrientedBox box;
    box.rotation = pose.rotation;
    box.center = pose * Eigen::Vector3d(0, model.size.y() / 2.0, 0);
    box.dimensions = model.size.cast<double>();
    return box;
  }

  void AddSurfaces(const SynthModel& model, const Rigid3d& pose, int instance) {
    for (const ModelPart& part : model.parts) {
      SynthSurface s{part.mesh, part.material, instance};
      TransformMesh(pose, &s.mesh);
      world_.surfaces.push_back(std::move(s));
    }
  }

  // Around the objects, far enough to keep the chair out of the path; against a wall, on its
  // open side only.
  void ChooseView() {
    Vec2 lo = Vec2::Constant(1e9f), hi = -lo;
    float top = 0;
    for (const SynthObject& o : world_.objects) {
      lo = lo.cwiseMin(Vec2(o.true_box.center.x(), o.true_box.center.z()));
      hi = hi.cwiseMax(Vec2(o.true_box.center.x(), o.true_box.center.z()));
      top = std::max(top, static_cast<float>(o.true_box.center.y()));
    }
    SynthView& view = world_.view;
    view.center = 0.5f * (lo + hi);
    float extent = 0;
    for (const Placed& p : placed_)
      extent =
          std::max(extent, (p.footprint.center - view.center).norm() + p.footprint.half.norm());
    view.radius = std::clamp(extent + 0.45f, 1.35f, 2.0f);
    view.target_height = std::clamp(0.6f * top, 0.2f, 0.5f);
    if (mode_ == ClutterMode::kWall) {
      view.arc_center = kPi / 2;  // towards +z, away from the wall
      view.max_sweep = 2.4f;
    }
  }

  const ClutterWorldOptions options_;
  std::mt19937_64 rng_;
  ClutterMode mode_;
  SynthWorld world_;
  std::vector<SynthModel> models_;
  std::vector<int> class_ids_;
  std::vector<bool> placed_object_;
  std::vector<Rigid3d> object_pose_;
  std::vector<int> to_stack_;
  std::deque<SynthModel> furniture_;  // a deque: Placed points into it while it grows
  std::vector<Furniture> furniture_kind_;
  std::vector<Placed> placed_;
  int central_ = -1;
  float wall_z_ = 0;
  Vec2 room_lo_ = Vec2::Zero(), room_hi_ = Vec2::Zero();
};

}  // namespace

const char* ClutterModeName(ClutterMode mode) {
  switch (mode) {
    case ClutterMode::kTouching:
      return "touching";
    case ClutterMode::kSideBySide:
      return "side-by-side";
    case ClutterMode::kStacked:
      return "stacked";
    case ClutterMode::kTable:
      return "table";
    case ClutterMode::kShelf:
      return "shelf";
    case ClutterMode::kContainer:
      return "container";
    case ClutterMode::kWall:
      return "wall";
    case ClutterMode::kThinPole:
      return "thin-pole";
    case ClutterMode::kNumModes:
      break;
  }
  return "";
}

std::optional<ClutterMode> FindClutterMode(const std::string& name) {
  for (int m = 0; m < static_cast<int>(ClutterMode::kNumModes); ++m) {
    if (name == ClutterModeName(static_cast<ClutterMode>(m))) return static_cast<ClutterMode>(m);
  }
  return std::nullopt;
}

SynthWorld BuildClutterWorld(const ClutterWorldOptions& options) {
  SL_CHECK(options.num_objects >= 0 && options.num_objects <= 12);
  return ClutterBuilder(options).Build();
}

}  // namespace scenelabel

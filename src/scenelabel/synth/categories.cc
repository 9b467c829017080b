#include "scenelabel/synth/categories.h"

#include <algorithm>
#include <cmath>

#include "scenelabel/synth/shapes.h"
#include "scenelabel/util/error.h"

namespace scenelabel {
namespace {

using Vec2 = Eigen::Vector2f;
using Vec3 = Eigen::Vector3f;

class Draw {
 public:
  explicit Draw(std::mt19937_64& rng) : rng_(rng) {}
  float operator()(float lo, float hi) { return lo + (hi - lo) * u_(rng_); }
  bool Chance(float p) { return u_(rng_) < p; }
  std::mt19937_64& rng() { return rng_; }

 private:
  std::mt19937_64& rng_;
  std::uniform_real_distribution<float> u_{0.0f, 1.0f};
};

Material Paint(const Vec3& base, float contrast, int pattern, float scale) {
  Material m;
  m.base_color = base;
  m.second_color = base * contrast;
  m.pattern = pattern;
  m.pattern_scale = scale;
  return m;
}

// A colour near `base`, each channel moved by up to `spread`.
Vec3 Near(Draw& d, const Vec3& base, float spread) {
  return (base + Vec3(d(-spread, spread), d(-spread, spread), d(-spread, spread)))
      .cwiseMax(0.05f)
      .cwiseMin(0.95f);
}

Mesh Rotated(Mesh mesh, const Eigen::Vector3d& axis, double angle, const Vec3& offset) {
  TransformMesh(Rigid3d(Eigen::Quaterniond(Eigen::AngleAxisd(angle, axis.normalized())),
                        offset.cast<double>()),
                &mesh);
  return mesh;
}

// Moves the parts so that the base is on y = 0 and the tight box is centred on x = z = 0.
void FinishModel(SynthModel* model) {
  Vec3 lo = Vec3::Constant(1e9f), hi = -lo;
  for (const ModelPart& part : model->parts) {
    for (const Vec3& v : part.mesh.vertices) {
      lo = lo.cwiseMin(v);
      hi = hi.cwiseMax(v);
    }
  }
  const Vec3 shift(-(lo.x() + hi.x()) / 2, -lo.y(), -(lo.z() + hi.z()) / 2);
  for (ModelPart& part : model->parts) {
    for (Vec3& v : part.mesh.vertices) v += shift;
  }
  for (float& h : model->support_heights) h += shift.y();
  model->size = hi - lo;
}

SynthModel Barrier(Draw& d) {
  SynthModel m;
  const float length = d(0.6f, 1.0f), height = d(0.45f, 0.8f);
  const float roll = d(0.0f, 1.0f);
  if (roll < 0.35f) {  // concrete: a trapezoid section along x
    m.variant = "concrete";
    const float w = d(0.3f, 0.5f), top = d(0.12f, 0.2f);
    Mesh body = MakePrism({{-w / 2, 0},
                           {w / 2, 0},
                           {w / 2, 0.06f},
                           {top / 2, height},
                           {-top / 2, height},
                           {-w / 2, 0.06f}},
                          length);
    m.parts.push_back({Rotated(body, Eigen::Vector3d::UnitY(), M_PI / 2, Vec3::Zero()),
                       Paint(Near(d, {0.62f, 0.61f, 0.58f}, 0.05f), 0.75f, 0, d(20, 40))});
    m.flat_top = true;
  } else if (roll < 0.6f) {  // stepped: three slabs, each narrower
    m.variant = "stepped";
    const float w = d(0.3f, 0.45f);
    const Material concrete = Paint(Near(d, {0.6f, 0.6f, 0.57f}, 0.06f), 0.7f, 0, d(20, 40));
    const float hs[3] = {0.4f * height, 0.35f * height, 0.25f * height};
    const float ws[3] = {w, 0.7f * w, 0.45f * w};
    float y = 0;
    for (int k = 0; k < 3; ++k) {
      m.parts.push_back({MakeBoxAt({length, hs[k], ws[k]}, {0, y, 0}), concrete});
      y += hs[k];
    }
    m.flat_top = true;
  } else {  // plastic A-frame: two panels leaning together on two feet, striped
    m.variant = "a-frame";
    const float lean = d(0.18f, 0.3f), panel = height / std::cos(lean), t = 0.025f;
    const Material plastic = Paint(
        d.Chance(0.5f) ? Vec3(0.85f, 0.15f, 0.12f) : Vec3(0.9f, 0.75f, 0.1f), 0.3f, 1, d(6, 12));
    for (const float side : {-1.0f, 1.0f}) {
      Mesh board = MakeBoxAt({length, panel, t}, Vec3::Zero());
      const float foot = std::sin(lean) * panel;
      m.parts.push_back(
          {Rotated(board, Eigen::Vector3d::UnitX(), side * lean, {0, 0, -side * foot}), plastic});
    }
    const Material dark = Paint({0.15f, 0.15f, 0.15f}, 0.8f, 0, 30);
    const float span = 2 * std::sin(lean) * panel + 0.08f;
    for (const float x : {-0.45f * length, 0.45f * length})
      m.parts.push_back({MakeBoxAt({0.06f, 0.04f, span}, {x, 0, 0}), dark});
  }
  FinishModel(&m);
  return m;
}

SynthModel Shoe(Draw& d) {
  SynthModel m;
  const float length = d(0.24f, 0.31f), width = d(0.085f, 0.11f), height = d(0.09f, 0.14f);
  m.variant = height > 0.12f ? "boot" : "sneaker";
  const Material sole = Paint(Near(d, {0.9f, 0.9f, 0.88f}, 0.08f), 0.85f, 0, 40);
  const Material upper =
      Paint(Near(d, {0.5f, 0.4f, 0.35f}, 0.35f), 0.55f, d.Chance(0.5f) ? 1 : 0, d(20, 45));
  m.parts.push_back({MakeSuperellipsoid({length / 2, 0.012f, width / 2}, 0.35f, 32), sole});
  // The upper: a rounded body over the back two thirds, lower towards the toe.
  Mesh heel = MakeSuperellipsoid({0.36f * length, (height - 0.02f) / 2, 0.46f * width}, 0.55f, 32);
  for (Vec3& v : heel.vertices) v += Vec3(-0.12f * length, 0.018f, 0);
  Mesh toe = MakeSuperellipsoid({0.3f * length, 0.3f * height, 0.45f * width}, 0.7f, 28);
  for (Vec3& v : toe.vertices) v += Vec3(0.17f * length, 0.015f, 0);
  m.parts.push_back({heel, upper});
  m.parts.push_back({toe, upper});
  FinishModel(&m);
  return m;
}

SynthModel Pillow(Draw& d) {
  SynthModel m;
  m.variant = "pillow";
  const Vec3 radii(d(0.2f, 0.3f), d(0.05f, 0.085f), d(0.15f, 0.24f));
  const int pattern = static_cast<int>(d.rng()() % 3);
  m.parts.push_back({MakeSuperellipsoid(radii, d(0.25f, 0.45f), 48),
                     Paint(Near(d, {0.55f, 0.55f, 0.6f}, 0.35f), 0.6f, pattern, d(8, 25))});
  FinishModel(&m);
  return m;
}

SynthModel Scooter(Draw& d) {
  SynthModel m;
  m.variant = "kick";
  const float deck = d(0.48f, 0.6f), deck_w = d(0.1f, 0.14f), wheel = d(0.05f, 0.09f);
  const float stem_r = d(0.012f, 0.017f), height = d(0.72f, 0.95f), bar = d(0.3f, 0.42f);
  const Material black = Paint(Near(d, {0.12f, 0.12f, 0.13f}, 0.05f), 0.6f, 0, 40);
  const Material metal = Paint(Near(d, {0.7f, 0.72f, 0.75f}, 0.2f), 0.7f, 1, 30);
  const Material tyre = Paint({0.08f, 0.08f, 0.08f}, 0.8f, 0, 50);
  const float deck_y = wheel * 0.9f;
  m.parts.push_back({MakeBoxAt({deck, 0.03f, deck_w}, {0, deck_y, 0}), black});
  for (const float x : {-deck / 2 + 0.02f, deck / 2 + 0.04f}) {
    m.parts.push_back({MakeCylinder({x, wheel, -0.013f}, {x, wheel, 0.013f}, wheel, 24), tyre});
  }
  // The stem leans back a little from the front wheel; the handlebar crosses it at the top.
  const float x_front = deck / 2 + 0.04f;
  const Vec3 stem_top(x_front - d(0.04f, 0.12f), height - stem_r, 0);
  m.parts.push_back({MakeCylinder({x_front, wheel, 0}, stem_top, stem_r, 14), metal});
  m.parts.push_back({MakeCylinder(stem_top - Vec3(0, 0, bar / 2), stem_top + Vec3(0, 0, bar / 2),
                                  d(0.011f, 0.014f), 12),
                     black});
  FinishModel(&m);
  return m;
}

SynthModel Box(Draw& d) {
  SynthModel m;
  m.variant = "cardboard";
  const Vec3 size(d(0.15f, 0.48f), d(0.1f, 0.38f), d(0.12f, 0.42f));
  const Vec3 brown = Near(d, {0.62f, 0.47f, 0.3f}, 0.08f);
  m.parts.push_back({MakeBox(size), Paint(brown, 0.8f, static_cast<int>(d.rng()() % 3), d(6, 20))});
  m.flat_top = true;
  FinishModel(&m);
  return m;
}

SynthModel FoodItem(Draw& d) {
  SynthModel m;
  const float roll = d(0.0f, 1.0f);
  const Material label =
      Paint(Near(d, {0.6f, 0.5f, 0.4f}, 0.35f), 0.4f, static_cast<int>(d.rng()() % 3), d(25, 60));
  if (roll < 0.4f) {  // a packet standing or lying
    m.variant = "packet";
    const Vec3 size(d(0.06f, 0.1f), d(0.02f, 0.04f), d(0.08f, 0.1f));
    m.parts.push_back(
        {d.Chance(0.5f) ? MakeBox(size) : MakeBox({size.x(), size.z(), size.y()}), label});
    m.flat_top = true;
  } else if (roll < 0.75f) {  // a can
    m.variant = "can";
    m.round = true;
    const float r = d(0.028f, 0.04f), h = d(0.07f, 0.1f);
    m.parts.push_back(
        {MakeLathe({{r * 0.9f, 0}, {r, 0.006f}, {r, h - 0.006f}, {r * 0.9f, h}}, 28), label});
  } else {  // a piece of fruit
    m.variant = "fruit";
    const float r = d(0.03f, 0.045f);
    m.parts.push_back({MakeSuperellipsoid({r, r * d(0.85f, 1.0f), r * d(0.9f, 1.0f)}, 1.0f, 24),
                       Paint(Near(d, {0.8f, 0.5f, 0.1f}, 0.15f), 0.8f, 0, 50)});
  }
  FinishModel(&m);
  return m;
}

SynthModel Pole(Draw& d) {
  SynthModel m;
  m.variant = "pole";
  m.round = true;
  const float rb = d(0.1f, 0.15f), base_h = d(0.015f, 0.03f), rp = d(0.0075f, 0.02f);
  const float height = d(0.8f, 1.5f);
  const Material metal = Paint(Near(d, {0.5f, 0.5f, 0.52f}, 0.3f), 0.7f, 1, 25);
  m.parts.push_back({MakeLathe({{rb, 0}, {rb, base_h * 0.6f}, {rb * 0.85f, base_h}}, 32), metal});
  m.parts.push_back({MakeLathe({{rp, base_h}, {rp, height}}, 12), metal});
  FinishModel(&m);
  return m;
}

}  // namespace

SynthModel ThinPole(float diameter, float height, std::mt19937_64& rng) {
  Draw d(rng);
  SynthModel m;
  m.variant = "thin pole";
  m.round = true;
  const Material metal = Paint(Near(d, {0.5f, 0.5f, 0.52f}, 0.3f), 0.7f, 1, 25);
  m.parts.push_back({MakeLathe({{diameter / 2, 0}, {diameter / 2, height}}, 16), metal});
  FinishModel(&m);
  return m;
}

namespace {

SynthModel Bottle(Draw& d) {
  SynthModel m;
  m.variant = "bottle";
  m.round = true;
  const float r = d(0.03f, 0.045f), h = d(0.15f, 0.24f), rn = d(0.011f, 0.015f);
  const float neck = d(0.04f, 0.08f);
  const Material glass = Paint(Near(d, {0.3f, 0.55f, 0.35f}, 0.25f), 0.6f, 1, d(15, 40));
  m.parts.push_back(
      {MakeLathe(
           {{r, 0.0f}, {r, h}, {0.6f * r, h + 0.03f}, {rn, h + 0.05f}, {rn, h + 0.05f + neck}}, 32),
       glass});
  FinishModel(&m);
  return m;
}

SynthModel Table(Draw& d) {
  SynthModel m;
  m.variant = "table";
  const float w = d(0.8f, 1.1f), depth = d(0.5f, 0.65f), h = d(0.6f, 0.74f), leg = 0.035f;
  const Material wood = Paint(Near(d, {0.55f, 0.38f, 0.22f}, 0.1f), 0.7f, 1, d(8, 16));
  m.parts.push_back({MakeBoxAt({w, 0.03f, depth}, {0, h - 0.03f, 0}), wood});
  for (const float sx : {-1.0f, 1.0f})
    for (const float sz : {-1.0f, 1.0f})
      m.parts.push_back(
          {MakeBoxAt({leg, h - 0.03f, leg}, {sx * (w / 2 - 0.05f), 0, sz * (depth / 2 - 0.05f)}),
           wood});
  m.support_heights = {h};
  m.support_half = Vec2(w / 2 - 0.03f, depth / 2 - 0.03f);
  m.flat_top = true;
  FinishModel(&m);
  return m;
}

SynthModel Shelf(Draw& d) {
  SynthModel m;
  m.variant = "shelf";
  const float w = d(0.8f, 1.0f), depth = d(0.3f, 0.36f), t = 0.02f;
  const Material board = Paint(Near(d, {0.85f, 0.83f, 0.78f}, 0.08f), 0.85f, 0, 20);
  const float levels[3] = {0.05f, 0.05f + d(0.34f, 0.38f), 0.05f + 2 * d(0.34f, 0.37f)};
  for (const float y : levels) {
    m.parts.push_back({MakeBoxAt({w - 2 * t, t, depth}, {0, y - t, 0}), board});
    m.support_heights.push_back(y);
  }
  m.support_heights.pop_back();  // the top board is above eye-level objects' reach: keep it empty
  for (const float sx : {-1.0f, 1.0f})
    m.parts.push_back({MakeBoxAt({t, levels[2], depth}, {sx * (w / 2 - t / 2), 0, 0}), board});
  m.support_half = Vec2(w / 2 - t - 0.02f, depth / 2 - 0.02f);
  FinishModel(&m);
  return m;
}

SynthModel Chair(Draw& d) {
  SynthModel m;
  m.variant = "chair";
  const float s = d(0.4f, 0.46f), h = d(0.43f, 0.48f), back = d(0.35f, 0.45f), leg = 0.03f;
  const Material mat = Paint(Near(d, {0.3f, 0.3f, 0.35f}, 0.25f), 0.7f, 0, 20);
  m.parts.push_back({MakeBoxAt({s, 0.04f, s}, {0, h - 0.04f, 0}), mat});
  for (const float sx : {-1.0f, 1.0f})
    for (const float sz : {-1.0f, 1.0f})
      m.parts.push_back(
          {MakeBoxAt({leg, h - 0.04f, leg}, {sx * (s / 2 - 0.03f), 0, sz * (s / 2 - 0.03f)}), mat});
  m.parts.push_back({MakeBoxAt({s, back, 0.03f}, {0, h, -s / 2 + 0.015f}), mat});
  FinishModel(&m);
  return m;
}

SynthModel OpenContainer(Draw& d) {
  SynthModel m;
  m.variant = "open container";
  const float l = d(0.38f, 0.5f), w = d(0.28f, 0.36f), h = d(0.16f, 0.24f), t = 0.008f;
  const Material card = Paint(Near(d, {0.6f, 0.45f, 0.28f}, 0.08f), 0.8f, 0, d(6, 14));
  m.parts.push_back({MakeBoxAt({l, t, w}, Vec3::Zero()), card});
  m.parts.push_back({MakeBoxAt({l, h, t}, {0, 0, -w / 2 + t / 2}), card});
  m.parts.push_back({MakeBoxAt({l, h, t}, {0, 0, w / 2 - t / 2}), card});
  m.parts.push_back({MakeBoxAt({t, h, w - 2 * t}, {-l / 2 + t / 2, 0, 0}), card});
  m.parts.push_back({MakeBoxAt({t, h, w - 2 * t}, {l / 2 - t / 2, 0, 0}), card});
  m.support_heights = {t};
  m.support_half = Vec2(l / 2 - t - 0.01f, w / 2 - t - 0.01f);
  FinishModel(&m);
  return m;
}

SynthModel Bin(Draw& d) {
  SynthModel m;
  m.variant = "bin";
  m.round = true;
  const float r = d(0.13f, 0.18f), h = d(0.3f, 0.4f);
  m.parts.push_back({MakeLathe({{0.85f * r, 0}, {r, h}}, 32),
                     Paint(Near(d, {0.3f, 0.4f, 0.5f}, 0.2f), 0.7f, 1, 20)});
  FinishModel(&m);
  return m;
}

SynthModel Cabinet(Draw& d) {
  SynthModel m;
  m.variant = "cabinet";
  const Vec3 size(d(0.8f, 1.2f), d(0.5f, 0.8f), d(0.4f, 0.5f));
  m.parts.push_back({MakeBox(size), RandomMaterial(d.rng())});
  m.flat_top = true;
  FinishModel(&m);
  return m;
}

}  // namespace

const std::vector<std::string>& ClutterClassNames() {
  static const std::vector<std::string> kNames = {"barrier", "shoe",      "pillow", "scooter",
                                                  "box",     "food_item", "pole",   "bottle"};
  return kNames;
}

Eigen::Vector3d TypicalClutterSize(int class_id) {
  switch (class_id) {
    case kBarrier:
      return {0.8, 0.62, 0.42};
    case kShoe:
      return {0.275, 0.115, 0.1};
    case kPillow:
      return {0.5, 0.135, 0.39};
    case kScooter:
      return {0.6, 0.84, 0.36};
    case kBox:
      return {0.32, 0.24, 0.27};
    case kFoodItem:
      return {0.075, 0.07, 0.075};
    case kPole:
      return {0.25, 1.15, 0.25};
    case kBottle:
      return {0.075, 0.31, 0.075};
    default:
      SL_CHECK(false);
  }
  return {};
}

SynthModel BuildClutterObject(int class_id, std::mt19937_64& rng) {
  Draw d(rng);
  switch (class_id) {
    case kBarrier:
      return Barrier(d);
    case kShoe:
      return Shoe(d);
    case kPillow:
      return Pillow(d);
    case kScooter:
      return Scooter(d);
    case kBox:
      return Box(d);
    case kFoodItem:
      return FoodItem(d);
    case kPole:
      return Pole(d);
    case kBottle:
      return Bottle(d);
    default:
      SL_CHECK(false);
  }
  return {};
}

const char* FurnitureName(Furniture kind) {
  switch (kind) {
    case Furniture::kTable:
      return "table";
    case Furniture::kShelf:
      return "shelf";
    case Furniture::kChair:
      return "chair";
    case Furniture::kOpenContainer:
      return "open container";
    case Furniture::kBin:
      return "bin";
    case Furniture::kCabinet:
      return "cabinet";
  }
  return "";
}

SynthModel BuildFurniture(Furniture kind, std::mt19937_64& rng) {
  Draw d(rng);
  switch (kind) {
    case Furniture::kTable:
      return Table(d);
    case Furniture::kShelf:
      return Shelf(d);
    case Furniture::kChair:
      return Chair(d);
    case Furniture::kOpenContainer:
      return OpenContainer(d);
    case Furniture::kBin:
      return Bin(d);
    case Furniture::kCabinet:
      return Cabinet(d);
  }
  return {};
}

}  // namespace scenelabel

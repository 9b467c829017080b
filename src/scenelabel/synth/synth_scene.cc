#include "scenelabel/synth/synth_scene.h"

#include <algorithm>
#include <cmath>
#include <random>

#include "scenelabel/synth/shapes.h"
#include "scenelabel/util/error.h"

namespace scenelabel {
namespace {

using Vec3 = Eigen::Vector3f;

float Hash(int x, int y, int z) {
  uint32_t h = static_cast<uint32_t>(x) * 374761393u + static_cast<uint32_t>(y) * 668265263u +
               static_cast<uint32_t>(z) * 2147483647u;
  h = (h ^ (h >> 13)) * 1274126177u;
  h ^= h >> 16;
  return static_cast<float>(h & 0xFFFFFF) / static_cast<float>(0xFFFFFF);
}

float ValueNoise(const Vec3& p) {
  const Eigen::Vector3f f = p.array().floor();
  const int x = static_cast<int>(f.x()), y = static_cast<int>(f.y()), z = static_cast<int>(f.z());
  Vec3 t = p - f;
  t = t.array() * t.array() * (3.0f - 2.0f * t.array());
  float c[2][2][2];
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j)
      for (int k = 0; k < 2; ++k) c[i][j][k] = Hash(x + i, y + j, z + k);
  auto lerp = [](float a, float b, float w) { return a + (b - a) * w; };
  const float x00 = lerp(c[0][0][0], c[1][0][0], t.x()), x10 = lerp(c[0][1][0], c[1][1][0], t.x());
  const float x01 = lerp(c[0][0][1], c[1][0][1], t.x()), x11 = lerp(c[0][1][1], c[1][1][1], t.x());
  return lerp(lerp(x00, x10, t.y()), lerp(x01, x11, t.y()), t.z());
}

struct Placement {
  float x, z, radius;
};

Rigid3d PoseOnFloor(float x, float z, float yaw) {
  return Rigid3d(Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitY())),
                 Eigen::Vector3d(x, 0, z));
}

// Builds object `class_id` in its own frame; returns the mesh and the tight box size (x, y, z).
Mesh BuildObjectMesh(int class_id, std::mt19937_64& rng, Vec3* size) {
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  switch (class_id) {
    case 0: {  // box
      *size = Vec3(0.18f + 0.2f * u(rng), 0.12f + 0.2f * u(rng), 0.15f + 0.15f * u(rng));
      return MakeBox(*size);
    }
    case 1: {  // bottle: body, shoulder, neck
      const float r = 0.035f + 0.012f * u(rng), h = 0.2f + 0.06f * u(rng), rn = 0.013f;
      std::vector<Eigen::Vector2f> profile = {
          {r, 0.0f}, {r, h}, {0.6f * r, h + 0.03f}, {rn, h + 0.05f}, {rn, h + 0.1f}};
      *size = Vec3(2 * r, h + 0.1f, 2 * r);
      return MakeLathe(profile, 32);
    }
    case 2: {  // thin pole on a round base (a floor lamp without its shade)
      const float h = 0.8f + 0.3f * u(rng), rb = 0.11f, rp = 0.012f;
      Mesh base = MakeLathe({{rb, 0.0f}, {rb, 0.02f}}, 32);
      Mesh pole = MakeLathe({{rp, 0.02f}, {rp, h}}, 12);
      base.Append(pole);
      *size = Vec3(2 * rb, h, 2 * rb);
      return base;
    }
    case 3: {  // soft rounded shape (a pouf / cushion)
      const Vec3 radii(0.16f + 0.08f * u(rng), 0.1f + 0.06f * u(rng), 0.14f + 0.06f * u(rng));
      *size = Vec3(2 * radii.x(), 2 * radii.y(), 2 * radii.z());
      return MakeSuperellipsoid(radii, 0.6f, 40);
    }
    default: {  // stool: a round seat on four thin legs
      const float h = 0.42f + 0.1f * u(rng), rs = 0.16f + 0.04f * u(rng), rl = 0.012f;
      Mesh stool = MakeLathe({{rs, h - 0.03f}, {rs, h}}, 40);
      const float d = rs * 0.75f;
      for (int k = 0; k < 4; ++k) {
        Mesh leg = MakeLathe({{rl, 0.0f}, {rl, h - 0.03f}}, 10);
        const float a = static_cast<float>(M_PI) * (0.25f + 0.5f * k);
        TransformMesh(PoseOnFloor(d * std::cos(a), d * std::sin(a), 0), &leg);
        stool.Append(leg);
      }
      *size = Vec3(2 * rs, h, 2 * rs);
      return stool;
    }
  }
}

void AddRoom(SynthWorld* world, std::mt19937_64& rng) {
  const float s = world->room_half_size, h = world->room_height;
  auto quad = [](const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d) {
    Mesh m;
    m.vertices = {a, b, c, d};
    m.triangles = {{0, 1, 2}, {0, 2, 3}};
    return m;
  };
  Material floor;
  floor.base_color = Vec3(0.55f, 0.42f, 0.3f);
  floor.second_color = Vec3(0.35f, 0.25f, 0.18f);
  floor.pattern = 2;
  floor.pattern_scale = 4.0f;
  // Floor and ceiling face inwards (+y / -y), walls face the centre.
  world->surfaces.push_back({quad({-s, 0, -s}, {-s, 0, s}, {s, 0, s}, {s, 0, -s}), floor, 0});
  for (int k = 0; k < 4; ++k) {
    Material wall = RandomMaterial(rng);
    wall.base_color = 0.5f * wall.base_color + Vec3(0.35f, 0.35f, 0.35f);
    const float a = static_cast<float>(M_PI) / 2 * k;
    const Vec3 n(std::cos(a), 0, std::sin(a));   // wall position direction
    const Vec3 t(-std::sin(a), 0, std::cos(a));  // along the wall
    const Vec3 c = s * n;
    world->surfaces.push_back(
        {quad(c - s * t, c + s * t, c + s * t + Vec3(0, h, 0), c - s * t + Vec3(0, h, 0)), wall,
         0});
  }
  Material ceiling;
  ceiling.base_color = Vec3(0.85f, 0.85f, 0.82f);
  ceiling.second_color = Vec3(0.7f, 0.7f, 0.7f);
  world->surfaces.push_back({quad({-s, h, -s}, {s, h, -s}, {s, h, s}, {-s, h, s}), ceiling, 0});
  // A low table-like block by one wall gives the room some clutter that is not annotated.
  Mesh block = MakeBox(Vec3(1.0f, 0.45f, 0.5f));
  TransformMesh(PoseOnFloor(0.3f, -s + 0.4f, 0.0f), &block);
  world->surfaces.push_back({block, RandomMaterial(rng), 0});
}

}  // namespace

Material RandomMaterial(std::mt19937_64& rng) {
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  Material m;
  m.base_color = Vec3(0.2f + 0.7f * u(rng), 0.2f + 0.7f * u(rng), 0.2f + 0.7f * u(rng));
  m.second_color = m.base_color * (0.4f + 0.3f * u(rng));
  m.pattern_scale = 15.0f + 25.0f * u(rng);
  m.pattern = static_cast<int>(rng() % 3);
  return m;
}

const std::vector<std::string>& SynthClassNames() {
  static const std::vector<std::string> kNames = {"box", "bottle", "pole", "pouf", "stool"};
  return kNames;
}

SynthWorld BuildSynthWorld(const SynthWorldOptions& options) {
  SL_CHECK(options.num_objects >= 1 && options.num_objects <= 12);
  std::mt19937_64 rng(options.seed * 7919 + 17);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  SynthWorld world;
  AddRoom(&world, rng);
  std::vector<Placement> placed;
  const int num_classes = static_cast<int>(SynthClassNames().size());
  for (int k = 0; k < options.num_objects; ++k) {
    const int class_id = k < num_classes ? k : static_cast<int>(rng() % num_classes);
    Vec3 size;
    Mesh mesh = BuildObjectMesh(class_id, rng, &size);
    const float radius = 0.5f * std::hypot(size.x(), size.z()) + 0.05f;
    // Rejection sampling of a free spot in a disc around the origin.
    float x = 0, z = 0;
    for (int attempt = 0; attempt < 1000; ++attempt) {
      const float a = 2 * static_cast<float>(M_PI) * u(rng);
      const float r = 0.75f * std::sqrt(u(rng));
      x = r * std::cos(a);
      z = r * std::sin(a);
      bool free = true;
      for (const Placement& p : placed)
        free = free && std::hypot(p.x - x, p.z - z) > p.radius + radius;
      if (free) break;
    }
    placed.push_back({x, z, radius});
    const float yaw = 2 * static_cast<float>(M_PI) * u(rng);
    const Rigid3d floor_from_object = PoseOnFloor(x, z, yaw);
    TransformMesh(floor_from_object, &mesh);
    SynthObject object;
    object.class_id = class_id;
    object.class_name = SynthClassNames()[class_id];
    object.true_box.rotation = floor_from_object.rotation;
    object.true_box.center = floor_from_object * Eigen::Vector3d(0, size.y() / 2, 0);
    object.true_box.dimensions = size.cast<double>();
    // The bottle and the pole are lathes, the stool's seat a disc its legs stay under: any yaw of
    // their box is as tight.
    object.round = class_id == 1 || class_id == 2 || class_id == 4;
    world.objects.push_back(object);
    world.surfaces.push_back({mesh, RandomMaterial(rng), k + 1});
  }
  for (SynthSurface& s : world.surfaces) s.mesh.ComputeVertexNormals();
  return world;
}

Eigen::Vector3f ShadeSurface(const Material& material, const Vec3& point, const Vec3& normal) {
  const Vec3 p = point * material.pattern_scale;
  float w = 0.0f;
  switch (material.pattern) {
    case 1:
      w = 0.5f + 0.5f * std::sin(p.x() + 0.7f * p.y() + 0.3f * p.z());
      w = 0.7f * w + 0.3f * ValueNoise(p * 3.0f);
      break;
    case 2: {
      const int c = static_cast<int>(std::floor(p.x())) + static_cast<int>(std::floor(p.z())) +
                    static_cast<int>(std::floor(p.y()));
      w = 0.6f * static_cast<float>(c & 1) + 0.4f * ValueNoise(p * 8.0f);
      break;
    }
    default:
      w = 0.6f * ValueNoise(p) + 0.4f * ValueNoise(p * 4.1f);
  }
  const Vec3 albedo = material.base_color * (1 - w) + material.second_color * w;
  // A soft key light from above and to the side, plus ambient.
  const Vec3 light = Vec3(0.3f, 0.9f, 0.3f).normalized();
  const float diffuse = std::max(0.0f, normal.dot(light));
  const Vec3 rgb = albedo * (0.45f + 0.6f * diffuse);
  return (255.0f * rgb).cwiseMin(255.0f).cwiseMax(0.0f);
}

}  // namespace scenelabel

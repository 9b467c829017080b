#include "scenelabel/synth/shapes.h"

#include <cmath>

namespace scenelabel {
namespace {

void AddQuad(Mesh* m, int a, int b, int c, int d) {
  m->triangles.emplace_back(a, b, c);
  m->triangles.emplace_back(a, c, d);
}

}  // namespace

Mesh MakeBox(const Eigen::Vector3f& size) {
  Mesh m;
  const float x = size.x() / 2, z = size.z() / 2, h = size.y();
  // Each face has its own 4 vertices so that normals stay sharp.
  const Eigen::Vector3f c[8] = {{-x, 0, -z}, {x, 0, -z}, {x, h, -z}, {-x, h, -z},
                                {-x, 0, z},  {x, 0, z},  {x, h, z},  {-x, h, z}};
  const int faces[6][4] = {{4, 5, 6, 7}, {1, 0, 3, 2}, {5, 1, 2, 6},
                           {0, 4, 7, 3}, {7, 6, 2, 3}, {0, 1, 5, 4}};
  for (const auto& f : faces) {
    const int base = static_cast<int>(m.vertices.size());
    for (int k = 0; k < 4; ++k) m.vertices.push_back(c[f[k]]);
    AddQuad(&m, base, base + 1, base + 2, base + 3);
  }
  return m;
}

Mesh MakeLathe(const std::vector<Eigen::Vector2f>& profile, int segments) {
  Mesh m;
  const int rings = static_cast<int>(profile.size());
  for (int r = 0; r < rings; ++r) {
    for (int s = 0; s < segments; ++s) {
      const float a = 2.0f * static_cast<float>(M_PI) * s / segments;
      m.vertices.emplace_back(profile[r].x() * std::cos(a), profile[r].y(),
                              -profile[r].x() * std::sin(a));
    }
  }
  for (int r = 0; r + 1 < rings; ++r) {
    for (int s = 0; s < segments; ++s) {
      const int s1 = (s + 1) % segments;
      AddQuad(&m, r * segments + s, r * segments + s1, (r + 1) * segments + s1,
              (r + 1) * segments + s);
    }
  }
  auto cap = [&](int ring, bool top) {
    if (profile[ring].x() <= 0) return;
    const int centre = static_cast<int>(m.vertices.size());
    m.vertices.emplace_back(0.0f, profile[ring].y(), 0.0f);
    for (int s = 0; s < segments; ++s) {
      const int a = ring * segments + s, b = ring * segments + (s + 1) % segments;
      if (top)
        m.triangles.emplace_back(centre, a, b);
      else
        m.triangles.emplace_back(centre, b, a);
    }
  };
  cap(0, false);
  cap(rings - 1, true);
  return m;
}

Mesh MakeSuperellipsoid(const Eigen::Vector3f& radii, float exponent, int segments) {
  auto signed_pow = [](float v, float e) { return std::copysign(std::pow(std::abs(v), e), v); };
  Mesh m;
  const int rings = segments / 2;
  for (int i = 0; i <= rings; ++i) {
    const float phi = -static_cast<float>(M_PI) / 2 + static_cast<float>(M_PI) * i / rings;
    for (int s = 0; s < segments; ++s) {
      const float theta = 2.0f * static_cast<float>(M_PI) * s / segments;
      const float cp = signed_pow(std::cos(phi), exponent);
      m.vertices.emplace_back(radii.x() * cp * signed_pow(std::cos(theta), exponent),
                              radii.y() * (1.0f + signed_pow(std::sin(phi), exponent)),
                              -radii.z() * cp * signed_pow(std::sin(theta), exponent));
    }
  }
  for (int i = 0; i < rings; ++i) {
    for (int s = 0; s < segments; ++s) {
      const int s1 = (s + 1) % segments;
      AddQuad(&m, i * segments + s, i * segments + s1, (i + 1) * segments + s1,
              (i + 1) * segments + s);
    }
  }
  return m;
}

Mesh MakePrism(const std::vector<Eigen::Vector2f>& profile, float depth) {
  Mesh m;
  const int n = static_cast<int>(profile.size());
  const float z = depth / 2;
  // Side quads with their own vertices (sharp edges), then the two caps as fans.
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector2f& a = profile[i];
    const Eigen::Vector2f& b = profile[(i + 1) % n];
    const int base = static_cast<int>(m.vertices.size());
    m.vertices.insert(
        m.vertices.end(),
        {{a.x(), a.y(), z}, {a.x(), a.y(), -z}, {b.x(), b.y(), -z}, {b.x(), b.y(), z}});
    AddQuad(&m, base, base + 1, base + 2, base + 3);
  }
  for (const float side : {z, -z}) {
    const int base = static_cast<int>(m.vertices.size());
    for (const Eigen::Vector2f& p : profile) m.vertices.emplace_back(p.x(), p.y(), side);
    for (int i = 1; i + 1 < n; ++i) {
      if (side > 0)
        m.triangles.emplace_back(base, base + i, base + i + 1);
      else
        m.triangles.emplace_back(base, base + i + 1, base + i);
    }
  }
  return m;
}

Mesh MakeCylinder(const Eigen::Vector3f& a, const Eigen::Vector3f& b, float radius, int segments) {
  const Eigen::Vector3f axis = b - a;
  Mesh m = MakeLathe({{radius, 0.0f}, {radius, axis.norm()}}, segments);
  const Eigen::Quaterniond rotation = Eigen::Quaterniond::FromTwoVectors(
      Eigen::Vector3d::UnitY(), axis.cast<double>().normalized());
  TransformMesh(Rigid3d(rotation, a.cast<double>()), &m);
  return m;
}

Mesh MakeBoxAt(const Eigen::Vector3f& size, const Eigen::Vector3f& center) {
  Mesh m = MakeBox(size);
  for (Eigen::Vector3f& v : m.vertices) v += center;
  return m;
}

void TransformMesh(const Rigid3d& target_from_mesh, Mesh* mesh) {
  for (Eigen::Vector3f& v : mesh->vertices) {
    v = (target_from_mesh * v.cast<double>()).cast<float>();
  }
  if (mesh->HasNormals()) {
    const Eigen::Matrix3f r = target_from_mesh.rotation.toRotationMatrix().cast<float>();
    for (Eigen::Vector3f& n : mesh->normals) n = r * n;
  }
}

}  // namespace scenelabel

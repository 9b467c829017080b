#include "scenelabel/io/ply_io.h"

#include <open3d/geometry/PointCloud.h>
#include <open3d/geometry/TriangleMesh.h>
#include <open3d/io/PointCloudIO.h>
#include <open3d/io/TriangleMeshIO.h>
#include <open3d/utility/Logging.h>
#include <unistd.h>

#include "scenelabel/util/error.h"

namespace scenelabel {
namespace fs = std::filesystem;
namespace {

void QuietOpen3D() { open3d::utility::SetVerbosityLevel(open3d::utility::VerbosityLevel::Error); }

fs::path TempPathFor(const fs::path& path) {
  return path.parent_path() /
         ("." + path.stem().string() + ".tmp-" + std::to_string(::getpid()) + ".ply");
}

void RenameIntoPlace(const fs::path& temp, const fs::path& path) {
  std::error_code ec;
  fs::rename(temp, path, ec);
  if (ec) {
    fs::remove(temp, ec);
    throw InputError(path.string(), "", "cannot be written");
  }
}

template <typename T>
std::vector<Eigen::Vector3f> ToFloat(const std::vector<T>& in) {
  std::vector<Eigen::Vector3f> out(in.size());
  for (size_t i = 0; i < in.size(); ++i) out[i] = in[i].template cast<float>();
  return out;
}

std::vector<Eigen::Vector3d> ToDouble(const std::vector<Eigen::Vector3f>& in) {
  std::vector<Eigen::Vector3d> out(in.size());
  for (size_t i = 0; i < in.size(); ++i) out[i] = in[i].cast<double>();
  return out;
}

void CheckReadable(const fs::path& path) {
  if (!fs::exists(path)) throw InputError(path.string(), "", "file not found");
}

}  // namespace

Mesh ReadMesh(const fs::path& path) {
  QuietOpen3D();
  CheckReadable(path);
  open3d::geometry::TriangleMesh o3d;
  if (!open3d::io::ReadTriangleMesh(path.string(), o3d) || o3d.vertices_.empty()) {
    throw InputError(path.string(), "", "expected a PLY triangle mesh with vertices, got none");
  }
  Mesh mesh;
  mesh.vertices = ToFloat(o3d.vertices_);
  if (o3d.HasVertexNormals()) mesh.normals = ToFloat(o3d.vertex_normals_);
  if (o3d.HasVertexColors()) mesh.colors = ToFloat(o3d.vertex_colors_);
  mesh.triangles.assign(o3d.triangles_.begin(), o3d.triangles_.end());
  for (const Eigen::Vector3i& t : mesh.triangles) {
    if ((t.array() < 0).any() || (t.array() >= static_cast<int>(mesh.vertices.size())).any()) {
      throw InputError(path.string(), "faces",
                       "expected vertex indices below " + std::to_string(mesh.vertices.size()));
    }
  }
  return mesh;
}

PointCloud ReadPointCloud(const fs::path& path) {
  QuietOpen3D();
  CheckReadable(path);
  open3d::geometry::PointCloud o3d;
  if (!open3d::io::ReadPointCloud(path.string(), o3d) || o3d.points_.empty()) {
    throw InputError(path.string(), "", "expected a PLY point cloud with points, got none");
  }
  PointCloud cloud;
  cloud.points = ToFloat(o3d.points_);
  if (o3d.HasNormals()) cloud.normals = ToFloat(o3d.normals_);
  if (o3d.HasColors()) cloud.colors = ToFloat(o3d.colors_);
  return cloud;
}

void WriteMesh(const fs::path& path, const Mesh& mesh) {
  QuietOpen3D();
  open3d::geometry::TriangleMesh o3d;
  o3d.vertices_ = ToDouble(mesh.vertices);
  if (mesh.HasNormals()) o3d.vertex_normals_ = ToDouble(mesh.normals);
  if (mesh.HasColors()) o3d.vertex_colors_ = ToDouble(mesh.colors);
  o3d.triangles_.assign(mesh.triangles.begin(), mesh.triangles.end());
  const fs::path temp = TempPathFor(path);
  if (!open3d::io::WriteTriangleMesh(temp.string(), o3d, /*write_ascii=*/false,
                                     /*compressed=*/false, mesh.HasNormals(), mesh.HasColors(),
                                     /*write_triangle_uvs=*/false)) {
    std::error_code ec;
    fs::remove(temp, ec);
    throw InputError(path.string(), "", "cannot be written");
  }
  RenameIntoPlace(temp, path);
}

void WritePointCloud(const fs::path& path, const PointCloud& cloud) {
  QuietOpen3D();
  open3d::geometry::PointCloud o3d;
  o3d.points_ = ToDouble(cloud.points);
  if (cloud.normals.size() == cloud.points.size()) o3d.normals_ = ToDouble(cloud.normals);
  if (cloud.colors.size() == cloud.points.size()) o3d.colors_ = ToDouble(cloud.colors);
  const fs::path temp = TempPathFor(path);
  if (!open3d::io::WritePointCloud(temp.string(), o3d)) {
    std::error_code ec;
    fs::remove(temp, ec);
    throw InputError(path.string(), "", "cannot be written");
  }
  RenameIntoPlace(temp, path);
}

}  // namespace scenelabel

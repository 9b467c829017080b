#include "scenelabel/io/ply_io.h"

#include <fcntl.h>
#include <open3d/geometry/PointCloud.h>
#include <open3d/geometry/TriangleMesh.h>
#include <open3d/io/PointCloudIO.h>
#include <open3d/io/TriangleMeshIO.h>
#include <open3d/utility/Logging.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>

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

// Binary PLY in the layout Open3D writes (double positions and normals, uchar colours, faces as
// "list uchar uint"), written here rather than by Open3D: its writer (RPly) reports a failed
// fwrite only on stderr, once per value, and still returns true, so a full disk left a torn
// file. Ours fails with one error naming the file.
class PlyWriter {
 public:
  explicit PlyWriter(const fs::path& path) : path_(path) {
    fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd_ < 0) Fail();
  }
  ~PlyWriter() {
    if (fd_ >= 0) ::close(fd_);
  }
  void Text(const std::string& text) { buffer_ += text; }
  template <typename T>
  void Value(T v) {
    const size_t at = buffer_.size();
    buffer_.resize(at + sizeof(T));
    std::memcpy(&buffer_[at], &v, sizeof(T));
    if (buffer_.size() >= (1u << 20)) Flush();
  }
  void Close() {
    Flush();
    const int fd = fd_;
    fd_ = -1;
    if (::close(fd) != 0) Fail();
  }

 private:
  void Flush() {
    size_t done = 0;
    while (done < buffer_.size()) {
      const ssize_t n = ::write(fd_, buffer_.data() + done, buffer_.size() - done);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) Fail();
      done += static_cast<size_t>(n);
    }
    buffer_.clear();
  }
  [[noreturn]] void Fail() {
    const std::string why = std::strerror(errno);
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
    std::error_code ec;
    fs::remove(path_, ec);
    throw InputError(path_.string(), "", "cannot be written: " + why);
  }

  fs::path path_;
  int fd_ = -1;
  std::string buffer_;
};

void WritePly(const fs::path& path, const std::vector<Eigen::Vector3f>& points,
              const std::vector<Eigen::Vector3f>& normals,
              const std::vector<Eigen::Vector3f>& colors,
              const std::vector<Eigen::Vector3i>* triangles) {
  const bool has_normals = !normals.empty() && normals.size() == points.size();
  const bool has_colors = !colors.empty() && colors.size() == points.size();
  PlyWriter out(path);
  std::string header = "ply\nformat binary_little_endian 1.0\ncomment Created by scenelabel\n";
  header += "element vertex " + std::to_string(points.size()) + "\n";
  header += "property double x\nproperty double y\nproperty double z\n";
  if (has_normals) header += "property double nx\nproperty double ny\nproperty double nz\n";
  if (has_colors) header += "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  if (triangles) {
    header += "element face " + std::to_string(triangles->size()) + "\n";
    header += "property list uchar uint vertex_indices\n";
  }
  out.Text(header + "end_header\n");
  for (size_t i = 0; i < points.size(); ++i) {
    for (int k = 0; k < 3; ++k) out.Value<double>(points[i][k]);
    if (has_normals)
      for (int k = 0; k < 3; ++k) out.Value<double>(normals[i][k]);
    if (has_colors) {
      for (int k = 0; k < 3; ++k) {
        const float c = std::clamp(colors[i][k], 0.0f, 1.0f);
        out.Value<uint8_t>(static_cast<uint8_t>(std::lround(255.0f * c)));
      }
    }
  }
  if (triangles) {
    for (const Eigen::Vector3i& t : *triangles) {
      out.Value<uint8_t>(3);
      for (int k = 0; k < 3; ++k) out.Value<uint32_t>(static_cast<uint32_t>(t[k]));
    }
  }
  out.Close();
}

template <typename T>
std::vector<Eigen::Vector3f> ToFloat(const std::vector<T>& in) {
  std::vector<Eigen::Vector3f> out(in.size());
  for (size_t i = 0; i < in.size(); ++i) out[i] = in[i].template cast<float>();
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
  const fs::path temp = TempPathFor(path);
  WritePly(temp, mesh.vertices, mesh.normals, mesh.colors, &mesh.triangles);
  RenameIntoPlace(temp, path);
}

void WritePointCloud(const fs::path& path, const PointCloud& cloud) {
  const fs::path temp = TempPathFor(path);
  WritePly(temp, cloud.points, cloud.normals, cloud.colors, nullptr);
  RenameIntoPlace(temp, path);
}

}  // namespace scenelabel

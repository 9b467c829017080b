// PLY meshes and point clouds (binary, vertex colours and normals), read and written through
// Open3D. Open3D types stay inside ply_io.cc.
#pragma once

#include <filesystem>

#include "scenelabel/geometry/mesh.h"

namespace scenelabel {

// Throws InputError naming the file when it is missing, unreadable or has no vertices.
Mesh ReadMesh(const std::filesystem::path& path);
PointCloud ReadPointCloud(const std::filesystem::path& path);

// Binary PLY, written to a temporary file and renamed into place.
void WriteMesh(const std::filesystem::path& path, const Mesh& mesh);
void WritePointCloud(const std::filesystem::path& path, const PointCloud& cloud);

}  // namespace scenelabel

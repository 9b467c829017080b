// The reference point of the benchmarks: Stray's published method, Open3D's legacy
// ScalableTSDFVolume (4 voxels of truncation) with the given poses. Two ways to feed it:
//   default: depth upsampled to the colour resolution (1920x1440), as the integrate benchmark
//     compares speed against;
//   --depth-resolution: the depth at its own resolution (256x192) with the colour scaled down to
//     it, and only high-confidence depth (confidence 2), as the paper's pipeline fuses it; the
//     label benchmark's baseline mesh.
// Poses: scene/trajectory.log when there is one, else frames.csv; --poses FILE (a frames.csv)
// overrides. Not part of the toolkit.
//
//   stray_baseline <scene> <out.ply> [--every N] [--voxel-size 0.01] [--max-depth 3]
//                  [--depth-resolution] [--poses frames.csv]
#include <open3d/camera/PinholeCameraIntrinsic.h>
#include <open3d/geometry/Image.h>
#include <open3d/geometry/RGBDImage.h>
#include <open3d/geometry/TriangleMesh.h>
#include <open3d/io/TriangleMeshIO.h>
#include <open3d/pipelines/integration/ScalableTSDFVolume.h>
#include <open3d/utility/Logging.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>

#include "scenelabel/io/camera_intrinsics.h"
#include "scenelabel/io/poses.h"
#include "scenelabel/io/scene_layout.h"
#include "scenelabel/util/text.h"

namespace o3d = open3d;
using namespace scenelabel;

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(
        stderr,
        "usage: stray_baseline <scene> <out.ply> [--every N] [--voxel-size m] [--max-depth m]\n");
    return 2;
  }
  const SceneLayout layout(argv[1]);
  const std::string out = argv[2];
  int every = 1;
  double voxel = 0.01, max_depth = 3.0;
  bool depth_resolution = false;
  std::string poses_file;
  for (int i = 3; i < argc; ++i) {
    const bool has_value = i + 1 < argc;
    if (!std::strcmp(argv[i], "--depth-resolution")) {
      depth_resolution = true;
    } else if (has_value && !std::strcmp(argv[i], "--every")) {
      every = std::atoi(argv[++i]);
    } else if (has_value && !std::strcmp(argv[i], "--voxel-size")) {
      voxel = std::atof(argv[++i]);
    } else if (has_value && !std::strcmp(argv[i], "--max-depth")) {
      max_depth = std::atof(argv[++i]);
    } else if (has_value && !std::strcmp(argv[i], "--poses")) {
      poses_file = argv[++i];
    } else {
      std::fprintf(stderr, "stray_baseline: unknown argument %s\n", argv[i]);
      return 2;
    }
  }
  o3d::utility::SetVerbosityLevel(o3d::utility::VerbosityLevel::Error);
  const CameraIntrinsics in = ReadCameraIntrinsics(layout.Intrinsics());
  const std::vector<FrameRecord> frames = ReadFramesCsv(layout.FramesCsv());
  std::vector<Rigid3d> poses;
  if (!poses_file.empty())
    for (const auto& f : ReadFramesCsv(poses_file)) poses.push_back(f.world_from_camera);
  else if (std::filesystem::exists(layout.TrajectoryLog()))
    poses = ReadTrajectoryLog(layout.TrajectoryLog());
  else
    for (const auto& f : frames) poses.push_back(f.world_from_camera);
  const cv::Mat first_depth =
      cv::imread(layout.DepthPath(FrameStem(frames.front().frame)).string(), cv::IMREAD_UNCHANGED);
  const PinholeCamera c =
      depth_resolution ? in.color.Scaled(first_depth.cols, first_depth.rows) : in.color;
  const o3d::camera::PinholeCameraIntrinsic intrinsic(c.width, c.height, c.fx, c.fy, c.cx, c.cy);
  o3d::pipelines::integration::ScalableTSDFVolume volume(
      voxel, 4 * voxel, o3d::pipelines::integration::TSDFVolumeColorType::RGB8);
  const auto start = std::chrono::steady_clock::now();
  int fused = 0;
  for (size_t i = 0; i < frames.size(); i += every) {
    const std::string stem = FrameStem(frames[i].frame);
    cv::Mat bgr = cv::imread(layout.ColorPath(stem).string(), cv::IMREAD_COLOR);
    cv::Mat depth = cv::imread(layout.DepthPath(stem).string(), cv::IMREAD_UNCHANGED);
    cv::Mat rgb, big;
    cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
    if (depth_resolution) {
      cv::resize(rgb, rgb, depth.size(), 0, 0, cv::INTER_AREA);
      big = depth.clone();
      const std::filesystem::path conf_path = layout.ConfidencePath(stem);
      if (std::filesystem::exists(conf_path)) {
        const cv::Mat confidence = cv::imread(conf_path.string(), cv::IMREAD_UNCHANGED);
        big.setTo(0, confidence < 2);
      }
    } else {
      cv::resize(depth, big, rgb.size(), 0, 0, cv::INTER_NEAREST);  // upsampled to colour size
    }
    o3d::geometry::Image color_image, depth_image;
    color_image.Prepare(rgb.cols, rgb.rows, 3, 1);
    std::memcpy(color_image.data_.data(), rgb.data, rgb.total() * 3);
    depth_image.Prepare(big.cols, big.rows, 1, 2);
    std::memcpy(depth_image.data_.data(), big.data, big.total() * 2);
    const auto rgbd = o3d::geometry::RGBDImage::CreateFromColorAndDepth(
        color_image, depth_image, in.depth_scale, max_depth, false);
    volume.Integrate(*rgbd, intrinsic, poses[i].Inverse().ToMatrix());
    ++fused;
  }
  const double fuse_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const auto mesh_start = std::chrono::steady_clock::now();
  const auto mesh = volume.ExtractTriangleMesh();
  const double mesh_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - mesh_start).count();
  o3d::io::WriteTriangleMesh(out, *mesh, /*write_ascii=*/false);
  std::printf(
      "{\"frames\": %d, \"fusion_s\": %.3f, \"mesh_s\": %.3f, \"s_per_frame\": %.4f, "
      "\"vertices\": %zu, \"triangles\": %zu}\n",
      fused, fuse_s, mesh_s, fuse_s / std::max(1, fused), mesh->vertices_.size(),
      mesh->triangles_.size());
  return 0;
}

// Images, PLY and video: round trips and corrupt files.
#include <gtest/gtest.h>

#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "scenelabel/io/image_io.h"
#include "scenelabel/io/ply_io.h"
#include "scenelabel/io/video.h"
#include "scenelabel/util/error.h"
#include "testing/testing.h"

namespace scenelabel {
namespace {
namespace fs = std::filesystem;
using testing::TempDir;

TEST(ImageIo, DepthPngRoundTripAndChecks) {
  TempDir dir;
  cv::Mat depth(4, 6, CV_16UC1);
  for (int i = 0; i < depth.rows * depth.cols; ++i) depth.at<uint16_t>(i) = 1000 + 7 * i;
  WritePng(dir / "d.png", depth);
  const cv::Mat back = ReadDepthPng(dir / "d.png", 6, 4);
  EXPECT_EQ(cv::countNonZero(back != depth), 0);
  EXPECT_EQ(ReadImageSize(dir / "d.png"), cv::Size(6, 4));
  EXPECT_THROW(ReadDepthPng(dir / "d.png", 8, 4), InputError);
  cv::Mat color(4, 6, CV_8UC3, cv::Scalar(1, 2, 3));
  WritePng(dir / "c.png", color);
  EXPECT_THROW(ReadDepthPng(dir / "c.png"), InputError);
  WriteJpeg(dir / "c.jpg", color, 90);
  EXPECT_EQ(ReadImageSize(dir / "c.jpg"), cv::Size(6, 4));
}

TEST(ImageIo, CorruptPngNamesTheFile) {
  TempDir dir;
  cv::Mat depth(40, 60, CV_16UC1, cv::Scalar(500));
  WritePng(dir / "d.png", depth);
  // Truncate the file to its first 30 bytes.
  fs::resize_file(dir / "d.png", 30);
  try {
    ReadDepthPng(dir / "d.png");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find((dir / "d.png").string()), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("corrupt"), std::string::npos);
  }
}

TEST(ImageIo, NpyDepthInMetresAndMillimetres) {
  TempDir dir;
  auto write_npy = [&](const fs::path& p, const std::string& descr, const void* data,
                       size_t bytes) {
    std::string header = "{'descr': '" + descr + "', 'fortran_order': False, 'shape': (2, 3), }";
    while ((10 + header.size() + 1) % 64 != 0) header += ' ';
    header += '\n';
    std::ofstream out(p, std::ios::binary);
    out.write("\x93NUMPY\x01\x00", 8);
    const uint16_t len = static_cast<uint16_t>(header.size());
    out.write(reinterpret_cast<const char*>(&len), 2);
    out << header;
    out.write(static_cast<const char*>(data), static_cast<std::streamsize>(bytes));
  };
  const float metres[6] = {1.0f, 0.5f, 0.0f, 2.25f, std::nanf(""), 0.001f};
  write_npy(dir / "m.npy", "<f4", metres, sizeof(metres));
  const cv::Mat a = ReadNpyDepth(dir / "m.npy");
  EXPECT_EQ(a.at<uint16_t>(0, 0), 1000);
  EXPECT_EQ(a.at<uint16_t>(1, 0), 2250);
  EXPECT_EQ(a.at<uint16_t>(1, 1), 0);
  const uint16_t mm[6] = {1, 2, 3, 4, 5, 6};
  write_npy(dir / "u.npy", "<u2", mm, sizeof(mm));
  EXPECT_EQ(ReadNpyDepth(dir / "u.npy").at<uint16_t>(1, 2), 6);
  write_npy(dir / "t.npy", "<u2", mm, 4);
  EXPECT_THROW(ReadNpyDepth(dir / "t.npy"), InputError);
}

TEST(PlyIo, MeshRoundTripWithColoursAndNormals) {
  TempDir dir;
  Mesh mesh;
  mesh.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  mesh.triangles = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  mesh.colors = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {1, 1, 1}};
  mesh.ComputeVertexNormals();
  WriteMesh(dir / "m.ply", mesh);
  const Mesh back = ReadMesh(dir / "m.ply");
  ASSERT_EQ(back.vertices.size(), 4u);
  ASSERT_EQ(back.triangles.size(), 4u);
  ASSERT_TRUE(back.HasColors());
  ASSERT_TRUE(back.HasNormals());
  EXPECT_EQ(back.triangles[3], Eigen::Vector3i(1, 2, 3));
  EXPECT_LT((back.colors[1] - Eigen::Vector3f(0, 1, 0)).norm(), 1e-2);
  PointCloud cloud;
  cloud.points = mesh.vertices;
  cloud.colors = mesh.colors;
  WritePointCloud(dir / "c.ply", cloud);
  EXPECT_EQ(ReadPointCloud(dir / "c.ply").points.size(), 4u);
  testing::WriteText(dir / "bad.ply", "ply\nformat ascii 1.0\nelement vertex 3\n");
  EXPECT_THROW(ReadMesh(dir / "bad.ply"), InputError);
  EXPECT_THROW(ReadMesh(dir / "missing.ply"), InputError);
}

TEST(Video, HevcRoundTripFrameCountAndContent) {
  TempDir dir;
  {
    VideoWriter::Options options;
    options.fps = 30;
    VideoWriter writer(dir / "v.mp4", 64, 48, options);
    for (int i = 0; i < 10; ++i) {
      cv::Mat frame(48, 64, CV_8UC3, cv::Scalar(20 * i, 100, 200 - 10 * i));
      writer.Write(frame);
    }
    writer.Close();
  }
  VideoReader reader(dir / "v.mp4", {});
  EXPECT_EQ(reader.width(), 64);
  EXPECT_EQ(reader.height(), 48);
  EXPECT_EQ(reader.frame_count(), 10);
  EXPECT_EQ(reader.codec_name(), "hevc");
  cv::Mat frame;
  int n = 0;
  while (reader.Read(&frame)) {
    EXPECT_NEAR(frame.at<cv::Vec3b>(24, 32)[0], 20 * n, 6) << n;
    ++n;
  }
  EXPECT_EQ(n, 10);
  VideoReader::Options half;
  half.output_width = 32;
  half.output_height = 24;
  VideoReader resized(dir / "v.mp4", half);
  ASSERT_TRUE(resized.Read(&frame));
  EXPECT_EQ(frame.size(), cv::Size(32, 24));
}

TEST(Video, RejectsTruncatedAndNonHevcFiles) {
  TempDir dir;
  {
    VideoWriter writer(dir / "v.mp4", 64, 48, {});
    for (int i = 0; i < 5; ++i) writer.Write(cv::Mat(48, 64, CV_8UC3, cv::Scalar(1, 2, 3)));
  }
  fs::copy_file(dir / "v.mp4", dir / "t.mp4");
  fs::resize_file(dir / "t.mp4", fs::file_size(dir / "t.mp4") / 3);
  EXPECT_THROW(
      {
        VideoReader reader(dir / "t.mp4", {});
        cv::Mat f;
        while (reader.Read(&f)) {
        }
      },
      InputError);
  testing::WriteText(dir / "x.mp4", "not a video at all");
  try {
    VideoReader reader(dir / "x.mp4", {});
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find((dir / "x.mp4").string()), std::string::npos);
  }
}

}  // namespace
}  // namespace scenelabel

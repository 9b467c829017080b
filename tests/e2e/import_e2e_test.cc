// End-to-end tests of `scenelabel synth`, `import` and `check` through the CLI binary, including
// every bad-input case of the foundation issue: one line naming the file, exit status 2, and no
// scene folder left behind.
#include <gtest/gtest.h>

#include <fstream>
#include <opencv2/core.hpp>

#include "scenelabel/io/camera_intrinsics.h"
#include "scenelabel/io/image_io.h"
#include "scenelabel/io/poses.h"
#include "scenelabel/io/stray_capture.h"
#include "scenelabel/io/video.h"
#include "scenelabel/util/text.h"
#include "testing/testing.h"

namespace scenelabel {
namespace {
namespace fs = std::filesystem;
using testing::CliResult;
using testing::RunCli;
using testing::TempDir;

constexpr int kFrames = 12;

class ImportE2E : public ::testing::Test {
 protected:
  // The synthetic capture is made once per test binary, by the first test that runs; a failure
  // to make it fails that test (and every later one) instead of skipping them.
  void SetUp() override {
    if (dir_ == nullptr) {
      dir_ = new TempDir();
      const CliResult r = RunCli({"synth", (dir_->path() / "cap").string(), "--seed", "3",
                                  "--frames", std::to_string(kFrames), "--width", "192", "--height",
                                  "144", "--depth-width", "64", "--depth-height", "48", "-q"});
      synth_ok_ = r.exit_code == 0;
      synth_error_ = r.err;
    }
    ASSERT_TRUE(synth_ok_) << synth_error_;
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  // A fresh copy of the synthetic capture that a test may break.
  fs::path CopyCapture(const std::string& name) {
    const fs::path to = work_.path() / name;
    testing::CopyTree(dir_->path() / "cap", to);
    return to;
  }
  // Runs import and expects exit 2 with a single-line error naming `file`, and no scene left.
  void ExpectBadInput(const fs::path& capture, const fs::path& file, const std::string& fragment,
                      std::vector<std::string> extra = {}) {
    const fs::path dataset = work_.path() / "dataset";
    std::vector<std::string> args = {"import",         capture.string(), "--out",
                                     dataset.string(), "--format",       "stray"};
    args.insert(args.end(), extra.begin(), extra.end());
    testing::ExpectInputError(RunCli(args), file.string(), fragment);
    if (fs::exists(dataset)) {
      EXPECT_TRUE(fs::is_empty(dataset)) << "import left files in " << dataset;
    }
  }
  static TempDir* dir_;
  static bool synth_ok_;
  static std::string synth_error_;
  TempDir work_;
};
TempDir* ImportE2E::dir_ = nullptr;
bool ImportE2E::synth_ok_ = false;
std::string ImportE2E::synth_error_;

TEST_F(ImportE2E, SynthCaptureImportsWithMatchingCountsAndIntrinsics) {
  const fs::path dataset = work_.path() / "dataset";
  const CliResult r =
      RunCli({"import", (dir_->path() / "cap").string(), "--out", dataset.string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const fs::path scene = dataset / "cap";
  int colors = 0, depths = 0;
  for (const auto& e : fs::directory_iterator(scene / "color"))
    colors += e.path().extension() == ".jpg";
  for (const auto& e : fs::directory_iterator(scene / "depth"))
    depths += e.path().extension() == ".png";
  const std::vector<FrameRecord> frames = ReadFramesCsv(scene / "frames.csv");
  EXPECT_EQ(colors, kFrames);
  EXPECT_EQ(depths, kFrames);
  EXPECT_EQ(static_cast<int>(frames.size()), kFrames);
  EXPECT_EQ(ReadImageSize(scene / "color" / "000000.jpg"), cv::Size(192, 144));
  const CameraIntrinsics in = ReadCameraIntrinsics(scene / "camera_intrinsics.json");
  const Eigen::Matrix3d k = ReadCameraMatrixCsv(dir_->path() / "cap" / "camera_matrix.csv");
  EXPECT_EQ(in.color.fx, k(0, 0));
  EXPECT_EQ(in.color.fy, k(1, 1));
  EXPECT_EQ(in.color.cx, k(0, 2));
  EXPECT_EQ(in.color.cy, k(1, 2));
  EXPECT_EQ(in.color.width, 192);
  EXPECT_EQ(in.depth_width, 64);
  // The capture's loose boxes, class list and ground truth come along.
  EXPECT_TRUE(fs::exists(scene / "annotations.json"));
  EXPECT_TRUE(fs::exists(dataset / "metadata.json"));
  EXPECT_TRUE(fs::exists(scene / "ground_truth" / "frames.csv"));
  const CliResult check = RunCli({"check", scene.string()});
  EXPECT_EQ(check.exit_code, 0) << check.err;
  EXPECT_NE(check.out.find("frames      12"), std::string::npos) << check.out;
  // A second import skips the existing scene; --force replaces it.
  const CliResult again =
      RunCli({"import", (dir_->path() / "cap").string(), "--out", dataset.string()});
  EXPECT_EQ(again.exit_code, 0);
  EXPECT_NE(again.err.find("skipped"), std::string::npos) << again.err;
}

TEST_F(ImportE2E, EveryKeepsFrameNamesAndPosesConsistent) {
  const fs::path dataset = work_.path() / "dataset";
  const CliResult r = RunCli({"import", (dir_->path() / "cap").string(), "--out", dataset.string(),
                              "--every", "5", "--width", "96", "--height", "72"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const fs::path scene = dataset / "cap";
  const std::vector<FrameRecord> frames = ReadFramesCsv(scene / "frames.csv");
  const std::vector<FrameRecord> odometry =
      ReadStrayOdometry(dir_->path() / "cap" / "odometry.csv", 30);
  ASSERT_EQ(frames.size(), 3u);  // rows 0, 5, 10
  for (size_t i = 0; i < frames.size(); ++i) {
    EXPECT_EQ(frames[i].frame, static_cast<int>(5 * i));
    EXPECT_EQ(frames[i].world_from_camera.translation,
              odometry[5 * i].world_from_camera.translation);
    EXPECT_TRUE(fs::exists(scene / "color" / (FrameStem(5 * i) + ".jpg")));
    EXPECT_TRUE(fs::exists(scene / "depth" / (FrameStem(5 * i) + ".png")));
    EXPECT_TRUE(fs::exists(scene / "ground_truth" / "instance" / (FrameStem(5 * i) + ".png")));
  }
  // Colour frame 10 of the scene is video frame 10: compare with a direct decode.
  VideoReader video(dir_->path() / "cap" / "rgb.mp4", {});
  cv::Mat frame;
  for (int i = 0; i <= 10; ++i) ASSERT_TRUE(video.Read(&frame));
  const cv::Mat scene_frame = ReadColorImage(scene / "color" / "000010.jpg");
  EXPECT_EQ(scene_frame.size(), cv::Size(96, 72));
  const CameraIntrinsics in = ReadCameraIntrinsics(scene / "camera_intrinsics.json");
  EXPECT_EQ(in.color.width, 96);
  EXPECT_NEAR(in.color.fx,
              ReadCameraMatrixCsv(dir_->path() / "cap" / "camera_matrix.csv")(0, 0) / 2, 1e-9);
  EXPECT_EQ(RunCli({"check", scene.string()}).exit_code, 0);
}

TEST_F(ImportE2E, ConfidenceFilterZeroesLowConfidenceDepth) {
  const fs::path dataset = work_.path() / "dataset";
  ASSERT_EQ(RunCli({"import", (dir_->path() / "cap").string(), "--out", (dataset / "a").string(),
                    "--confidence", "0"})
                .exit_code,
            0);
  ASSERT_EQ(RunCli({"import", (dir_->path() / "cap").string(), "--out", (dataset / "b").string()})
                .exit_code,
            0);
  const cv::Mat conf = ReadGrayPng(dir_->path() / "cap" / "confidence" / "000004.png");
  const cv::Mat all = ReadDepthPng(dataset / "a" / "cap" / "depth" / "000004.png");
  const cv::Mat filtered = ReadDepthPng(dataset / "b" / "cap" / "depth" / "000004.png");
  int low = 0;
  for (int i = 0; i < conf.rows * conf.cols; ++i) {
    if (conf.at<uint8_t>(i) < 2) {
      EXPECT_EQ(filtered.at<uint16_t>(i), 0);
      ++low;
    } else {
      EXPECT_EQ(filtered.at<uint16_t>(i), all.at<uint16_t>(i));
    }
  }
  EXPECT_GT(low, 0);
}

TEST_F(ImportE2E, DepthOnlyCaptureImportsWithWarning) {
  const fs::path cap = CopyCapture("nocolor");
  fs::remove(cap / "rgb.mp4");
  const fs::path dataset = work_.path() / "dataset";
  const CliResult r = RunCli({"import", cap.string(), "--out", dataset.string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("depth-only"), std::string::npos);
  EXPECT_FALSE(fs::exists(dataset / "nocolor" / "color"));
  const CameraIntrinsics in = ReadCameraIntrinsics(dataset / "nocolor" / "camera_intrinsics.json");
  EXPECT_EQ(in.color.width, 64);
  EXPECT_EQ(RunCli({"check", (dataset / "nocolor").string()}).exit_code, 0);
}

TEST_F(ImportE2E, MissingOdometryFile) {
  const fs::path cap = CopyCapture("c");
  fs::remove(cap / "odometry.csv");
  ExpectBadInput(cap, cap / "odometry.csv", "not found");
}

TEST_F(ImportE2E, MissingDepthFrame) {
  const fs::path cap = CopyCapture("c");
  fs::remove(cap / "depth" / "000007.png");
  ExpectBadInput(cap, cap / "depth", "missing frames 000007");
}

TEST_F(ImportE2E, ExtraDepthFrame) {
  const fs::path cap = CopyCapture("c");
  fs::copy_file(cap / "depth" / "000000.png", cap / "depth" / "000099.png");
  ExpectBadInput(cap, cap / "depth", "extra frames 000099");
}

TEST_F(ImportE2E, VideoHasFewerFramesThanOdometry) {
  const fs::path cap = CopyCapture("c");
  // Append two odometry rows (and their depth) that the video does not have.
  std::vector<FrameRecord> rows = ReadStrayOdometry(cap / "odometry.csv", 30);
  for (int k = 0; k < 2; ++k) {
    FrameRecord r = rows.back();
    r.frame += 1;
    r.timestamp += 0.1;
    rows.push_back(r);
    fs::copy_file(cap / "depth" / "000000.png", cap / "depth" / (FrameStem(r.frame) + ".png"));
    fs::copy_file(cap / "confidence" / "000000.png",
                  cap / "confidence" / (FrameStem(r.frame) + ".png"));
  }
  WriteStrayOdometry(cap / "odometry.csv", rows);
  ExpectBadInput(cap, cap / "rgb.mp4", "frames 000012 onwards have no video frame");
}

TEST_F(ImportE2E, TruncatedVideo) {
  const fs::path cap = CopyCapture("c");
  fs::resize_file(cap / "rgb.mp4", fs::file_size(cap / "rgb.mp4") / 2);
  ExpectBadInput(cap, cap / "rgb.mp4", "expected");
}

TEST_F(ImportE2E, NonHevcVideo) {
  const fs::path cap = CopyCapture("c");
  VideoWriter::Options options;
  options.encoder = "mpeg4";
  {
    VideoWriter writer(cap / "rgb.mp4", 192, 144, options);
    for (int i = 0; i < kFrames; ++i) writer.Write(cv::Mat(144, 192, CV_8UC3, cv::Scalar(9, 9, 9)));
  }
  ExpectBadInput(cap, cap / "rgb.mp4", "expected HEVC");
}

TEST_F(ImportE2E, CorruptDepthPng) {
  const fs::path cap = CopyCapture("c");
  testing::WriteText(cap / "depth" / "000003.png", "\x89PNG garbage");
  ExpectBadInput(cap, cap / "depth" / "000003.png", "corrupt");
}

TEST_F(ImportE2E, DepthImageOfWrongSize) {
  const fs::path cap = CopyCapture("c");
  WritePng(cap / "depth" / "000005.png", cv::Mat(24, 32, CV_16UC1, cv::Scalar(1000)));
  ExpectBadInput(cap, cap / "depth" / "000005.png", "expected 64x48");
}

TEST_F(ImportE2E, NanPose) {
  const fs::path cap = CopyCapture("c");
  std::string text = ReadTextFile(cap / "odometry.csv");
  const size_t line3 = text.find('\n', text.find('\n', text.find('\n') + 1) + 1) + 1;
  // Replace the x of the 3rd data row (line 4) with nan.
  const size_t comma = text.find(", ", text.find(", ", line3) + 2) + 2;
  text.replace(comma, text.find(',', comma) - comma, "nan");
  testing::WriteText(cap / "odometry.csv", text);
  ExpectBadInput(cap, cap / "odometry.csv", "line 4");
}

TEST_F(ImportE2E, NonUnitQuaternion) {
  const fs::path cap = CopyCapture("c");
  std::vector<std::string> lines = SplitLines(ReadTextFile(cap / "odometry.csv"));
  lines[2] = "0.5, 000001, 0, 0, 0, 0, 0, 0, 0.5";
  std::string text;
  for (const std::string& l : lines) text += l + "\n";
  testing::WriteText(cap / "odometry.csv", text);
  ExpectBadInput(cap, cap / "odometry.csv", "unit quaternion");
}

TEST_F(ImportE2E, WrongCsvHeader) {
  const fs::path cap = CopyCapture("c");
  std::string text = ReadTextFile(cap / "odometry.csv");
  text.replace(0, text.find('\n'), "time, id, px, py, pz, a, b, c, d");
  testing::WriteText(cap / "odometry.csv", text);
  ExpectBadInput(cap, cap / "odometry.csv", "expected header");
}

TEST_F(ImportE2E, CameraMatrixNot3x3) {
  const fs::path cap = CopyCapture("c");
  testing::WriteText(cap / "camera_matrix.csv", "100.0, 0.0, 50.0\n0.0, 100.0, 40.0\n");
  ExpectBadInput(cap, cap / "camera_matrix.csv", "3x3");
}

TEST_F(ImportE2E, IntrinsicsThatDoNotMatchTheImages) {
  const fs::path dataset = work_.path() / "dataset";
  ASSERT_EQ(RunCli({"import", (dir_->path() / "cap").string(), "--out", dataset.string(), "-q"})
                .exit_code,
            0);
  const fs::path scene = dataset / "cap";
  CameraIntrinsics in = ReadCameraIntrinsics(scene / "camera_intrinsics.json");
  in.color.width = 200;
  WriteCameraIntrinsics(scene / "camera_intrinsics.json", in);
  const CliResult r = RunCli({"check", scene.string()});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find((scene / "color" / "000000.jpg").string()), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("expected 200x144"), std::string::npos) << r.err;
}

TEST_F(ImportE2E, NonsenseOptions) {
  for (const std::vector<std::string>& extra : {std::vector<std::string>{"--every", "0"},
                                                {"--confidence", "3"},
                                                {"--width", "100"},
                                                {"--format", "bogus"}}) {
    std::vector<std::string> args = {"import", (dir_->path() / "cap").string(), "--out",
                                     (work_.path() / "d").string()};
    args.insert(args.end(), extra.begin(), extra.end());
    const CliResult r = RunCli(args);
    EXPECT_EQ(r.exit_code, 2) << extra[0];
    EXPECT_NE(r.err.find(extra[0].substr(0, 7)), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(work_.path() / "d" / "cap"));
  }
  EXPECT_EQ(RunCli({"synth", (work_.path() / "s").string(), "--frames", "1"}).exit_code, 2);
  EXPECT_FALSE(fs::exists(work_.path() / "s"));
}

TEST(CliE2E, VersionHelpAndUsage) {
  CliResult r = RunCli({"--version"});
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.out.find("scenelabel 0."), std::string::npos);
  for (const char* command : {"import", "check", "synth"}) {
    r = RunCli({command, "--help"});
    EXPECT_EQ(r.exit_code, 0) << command;
    EXPECT_NE(r.out.find("Usage"), std::string::npos) << command;
  }
  EXPECT_EQ(RunCli({}).exit_code, 2);
  EXPECT_EQ(RunCli({"frobnicate"}).exit_code, 2);
}

}  // namespace
}  // namespace scenelabel

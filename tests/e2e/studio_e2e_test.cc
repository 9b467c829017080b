// The studio in a real window under Xvfb (Mesa llvmpipe): a screenshot shows the mesh, and real
// mouse and key events (xdotool, tests/e2e/studio_xvfb.sh) place a box on an object and save it.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "scenelabel/io/annotations.h"
#include "scenelabel/io/image_io.h"
#include "scenelabel/util/text.h"
#include "testing/testing.h"

namespace scenelabel {
namespace {
namespace fs = std::filesystem;
using testing::CliResult;
using testing::Quote;
using testing::RunCli;
using testing::RunShell;
using testing::TempDir;

class StudioE2E : public ::testing::Test {
 protected:
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  // A small synthetic capture, imported and integrated once, without annotations.
  static fs::path Scene() {
    if (!dir_) {
      dir_ = new TempDir();
      const fs::path d = dir_->path();
      error_ = testing::MakeSynthScene(d, 4, 40);
      fs::remove(d / "ds" / "cap" / "annotations.json");
    }
    EXPECT_TRUE(error_.empty()) << error_;
    return dir_->path() / "ds" / "cap";
  }
  static TempDir* dir_;
  static std::string error_;
};
TempDir* StudioE2E::dir_ = nullptr;
std::string StudioE2E::error_;

TEST_F(StudioE2E, ScreenshotShowsTheMesh) {
  const fs::path shot = Scene().parent_path() / "shot.png";
  const CliResult r =
      RunShell("xvfb-run -a -s '-screen 0 1280x800x24' " + Quote(testing::CliBinary()) +
               " studio " + Quote(Scene().string()) + " --screenshot " + Quote(shot.string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const cv::Mat image = ReadColorImage(shot);
  ASSERT_EQ(image.cols, 1280);
  // The mesh covers a good part of the window with many distinct colours: not a blank frame.
  int differing = 0;
  const cv::Vec3b background = image.at<cv::Vec3b>(image.rows - 5, image.cols - 5);
  for (int row = 0; row < image.rows; row += 4)
    for (int col = 400; col < image.cols; col += 4)
      differing += image.at<cv::Vec3b>(row, col) != background;
  const int samples = (image.rows / 4) * ((image.cols - 400) / 4);
  EXPECT_GT(differing, samples / 10) << "the window looks blank";
  cv::Scalar mean, stddev;
  cv::meanStdDev(image(cv::Rect(400, 0, image.cols - 400, image.rows)), mean, stddev);
  EXPECT_GT(stddev[0] + stddev[1] + stddev[2], 15.0);  // a blank frame has 0
}

TEST_F(StudioE2E, MouseAndKeysPlaceABoxOnAnObjectAndSave) {
  const fs::path scene = Scene();
  // Look at the top of the first object from 1 m: the window centre is on it.
  const Annotations truth = ReadAnnotations(scene / "ground_truth" / "boxes.json");
  const OrientedBox& object = truth.boxes[0].box;
  const Eigen::Vector3d top =
      object.center + object.rotation * Eigen::Vector3d(0, 0.45 * object.dimensions.y(), 0);
  const std::string look =
      FormatDouble(top.x()) + "," + FormatDouble(top.y()) + "," + FormatDouble(top.z());
  const CliResult r = RunShell(
      "bash " + Quote((testing::SourceDir() / "tests/e2e/studio_xvfb.sh").string()) + " " +
      Quote(testing::CliBinary()) + " " + Quote(scene.string()) + " " + Quote(look) + " 1.0");
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  ASSERT_TRUE(fs::exists(scene / "annotations.json")) << r.err;
  const Annotations saved = ReadAnnotations(scene / "annotations.json");
  ASSERT_EQ(saved.boxes.size(), 1u);
  const OrientedBox& box = saved.boxes[0].box;
  // It stands on that object: upright, its bottom face centre on the object's surface.
  EXPECT_GT((box.rotation * Eigen::Vector3d::UnitY()).y(), 0.999);
  const Eigen::Vector3d bottom =
      box.center - box.rotation * Eigen::Vector3d(0, box.dimensions.y() / 2, 0);
  EXPECT_TRUE(object.Contains(bottom, 0.02)) << "bottom at " << bottom.transpose();
  EXPECT_EQ(saved.boxes[0].class_id, 0);
  EXPECT_FALSE(fs::exists(scene / "annotations.autosave.json"));
}

// Tab and Enter through the proposals with real keys, the X focus left as Xvfb has it: each Tab
// selects the next, each Enter accepts it. (On a clutter scene ImGui once took the second Tab to
// focus the panel's score slider, which then swallowed every key; this small scene does not
// always show that, the efficiency benchmark did.)
TEST_F(StudioE2E, TabAndEnterAcceptProposalsWithRealKeys) {
  const fs::path scene = Scene();
  const Annotations truth = ReadAnnotations(scene / "ground_truth" / "boxes.json");
  ASSERT_GE(truth.boxes.size(), 3u);
  Annotations start;
  for (size_t i = 0; i < 3; ++i) {
    ProposalAnnotation p;
    p.box = truth.boxes[i];
    p.score = 0.9 - 0.2 * static_cast<double>(i);
    start.proposals.push_back(p);
  }
  WriteAnnotations(scene / "annotations.json", start);
  const Eigen::Vector3d c = truth.boxes[0].box.center;
  const std::string look =
      FormatDouble(c.x()) + "," + FormatDouble(c.y()) + "," + FormatDouble(c.z());
  const CliResult r =
      RunShell("bash " + Quote((testing::SourceDir() / "tests/e2e/studio_xvfb.sh").string()) + " " +
               Quote(testing::CliBinary()) + " " + Quote(scene.string()) + " " + Quote(look) +
               " 2.0 keys:Tab,Return,Tab,Return");
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  const Annotations saved = ReadAnnotations(scene / "annotations.json");
  fs::remove(scene / "annotations.json");
  fs::remove(scene / "annotations.json.bak");
  ASSERT_EQ(saved.boxes.size(), 2u);
  ASSERT_EQ(saved.proposals.size(), 1u);
  EXPECT_LT((saved.boxes[0].box.center - truth.boxes[0].box.center).norm(), 1e-6);
  EXPECT_LT((saved.boxes[1].box.center - truth.boxes[1].box.center).norm(), 1e-6);
  EXPECT_NEAR(saved.proposals[0].score, 0.5, 1e-9);
}

}  // namespace
}  // namespace scenelabel

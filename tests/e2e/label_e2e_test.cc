// End-to-end tests of `scenelabel label`, `export` and `eval labels` on a small synthetic scene
// (import -> integrate -> label): IoU against the synthetic ground truth, COCO read back with a
// decoder written here from the COCO spec, YOLO and BOP field by field, and the bad-input cases
// (one line naming the file, nothing half-written).
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <set>

#include "scenelabel/io/annotations.h"
#include "scenelabel/io/image_io.h"
#include "scenelabel/io/poses.h"
#include "scenelabel/io/scene_layout.h"
#include "scenelabel/util/text.h"
#include "testing/testing.h"

namespace scenelabel {
namespace {
namespace fs = std::filesystem;
using testing::CliResult;
using testing::RunCli;
using testing::TempDir;

nlohmann::json ReadJson(const fs::path& path) { return nlohmann::json::parse(ReadTextFile(path)); }

// COCO compressed RLE, decoded as the COCO API specifies it (independent of our encoder):
// characters carry 5 bits each (value - 48), 0x20 = more follows, 0x10 on the last = negative;
// counts after the second are differences to the count two before; runs are column-major and
// start with background.
cv::Mat DecodeCocoRle(const std::string& s, int h, int w) {
  std::vector<long long> counts;
  size_t p = 0;
  while (p < s.size()) {
    long long x = 0;
    int k = 0;
    for (bool more = true; more; ++k) {
      const long long c = s[p++] - 48;
      x |= (c & 0x1f) << (5 * k);
      more = c & 0x20;
      if (!more && (c & 0x10)) x |= -1LL << (5 * (k + 1));
    }
    if (counts.size() > 2) x += counts[counts.size() - 2];
    counts.push_back(x);
  }
  cv::Mat mask = cv::Mat::zeros(h, w, CV_8UC1);
  long long pos = 0;
  for (size_t i = 0; i < counts.size(); ++i) {
    for (long long j = 0; j < counts[i]; ++j, ++pos) {
      if (i % 2 == 1) mask.at<uint8_t>(static_cast<int>(pos % h), static_cast<int>(pos / h)) = 1;
    }
  }
  EXPECT_EQ(pos, 1LL * h * w);
  return mask;
}

TEST(CocoRle, KnownStrings) {
  // 3x3 with the centre set: runs 4, 1, 4.
  cv::Mat m = DecodeCocoRle("414", 3, 3);
  EXPECT_EQ(cv::countNonZero(m), 1);
  EXPECT_EQ(m.at<uint8_t>(1, 1), 1);
  // Runs 1, 40, 1, 5 on a 47x1 column: 40 needs two characters, 5 - 40 is negative.
  m = DecodeCocoRle("1X11mN", 47, 1);
  EXPECT_EQ(cv::countNonZero(m), 45);
  EXPECT_EQ(m.at<uint8_t>(0, 0), 0);
  EXPECT_EQ(m.at<uint8_t>(41, 0), 0);
}

class LabelE2E : public ::testing::Test {
 protected:
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  // A 60-frame 320x240 synthetic capture, imported and integrated once per process.
  static fs::path Scene() {
    if (!dir_) {
      dir_ = new TempDir();
      setup_error_ = testing::MakeSynthScene(dir_->path(), 4, 60, {{"label", "-q"}});
    }
    EXPECT_TRUE(setup_error_.empty()) << setup_error_;
    return dir_->path() / "ds" / "cap";
  }
  fs::path CopyScene(const std::string& name) {
    const fs::path to = work_.path() / "ds" / name;
    testing::CopyTree(Scene(), to);
    fs::copy_file(Scene().parent_path() / "metadata.json", work_.path() / "ds" / "metadata.json",
                  fs::copy_options::overwrite_existing);
    return to;
  }
  // label must fail with exit 2 naming `file`, and leave labels/ as it was.
  void ExpectBadLabel(const fs::path& scene, const fs::path& file, const std::string& fragment,
                      std::vector<std::string> extra = {}) {
    const std::string before = ReadTextFile(scene / "labels" / "label_report.json");
    std::vector<std::string> args = {"label", scene.string()};
    args.insert(args.end(), extra.begin(), extra.end());
    testing::ExpectInputError(RunCli(args), file.string(), fragment);
    EXPECT_EQ(ReadTextFile(scene / "labels" / "label_report.json"), before) << "labels/ changed";
    for (const auto& entry : fs::directory_iterator(scene))
      EXPECT_EQ(entry.path().filename().string().find(".labels.partial"), std::string::npos);
  }
  static TempDir* dir_;
  static std::string setup_error_;
  TempDir work_;
};
TempDir* LabelE2E::dir_ = nullptr;
std::string LabelE2E::setup_error_;

TEST_F(LabelE2E, LabelsEveryFrameAndScoresWellAgainstGroundTruth) {
  const fs::path scene = Scene();
  const std::vector<FrameRecord> frames = ReadFramesCsv(scene / "frames.csv");
  for (const char* sub : {"instance", "semantic"}) {
    int n = 0;
    for (const auto& e : fs::directory_iterator(scene / "labels" / sub))
      n += e.path().extension() == ".png";
    EXPECT_EQ(n, static_cast<int>(frames.size())) << sub;
  }
  const cv::Mat instance = ReadDepthPng(scene / "labels" / "instance" / "000030.png", 320, 240);
  EXPECT_GT(cv::countNonZero(instance), 1000);
  const nlohmann::json report = ReadJson(scene / "labels" / "label_report.json");
  EXPECT_EQ(report["frames"]["labelled"], 60);
  EXPECT_EQ(report["geometry"]["boxes_refined"], 5);
  EXPECT_GT(report["geometry"]["support_triangles_released"].get<int>(), 0);
  EXPECT_EQ(report["geometry"]["ownership"], "surface");
  EXPECT_EQ(report["geometry"]["fine_edge_filter"], "auto");  // label's default for the re-fusion
  // Every object here is small: all are re-fused at the fine voxel.
  ASSERT_EQ(report["geometry"]["fine_voxel_size_m_per_box"].size(), 5u);
  for (const nlohmann::json& v : report["geometry"]["fine_voxel_size_m_per_box"])
    EXPECT_DOUBLE_EQ(v.get<double>(), 0.003);

  const CliResult eval = RunCli({"eval", "labels", scene.string(), "--json"});
  ASSERT_EQ(eval.exit_code, 0) << eval.err;
  const nlohmann::json scores = nlohmann::json::parse(eval.out);
  std::printf("mask IoU %.3f, box IoU %.3f\n", scores["mask_iou_mean"].get<double>(),
              scores["box_iou_mean"].get<double>());
  EXPECT_GT(scores["mask_iou_mean"].get<double>(), 0.85);
  EXPECT_GT(scores["box_iou_mean"].get<double>(), 0.85);
  EXPECT_EQ(scores["classes"].size(), 5u);
  // Per object: each matched to its own label instance; their samples make up the mean.
  ASSERT_EQ(scores["objects"].size(), 5u);
  std::set<int> matched;
  double weighted = 0;
  int samples = 0;
  for (const nlohmann::json& o : scores["objects"]) {
    EXPECT_GE(o["label_value"].get<int>(), 1) << o.dump();
    matched.insert(o["label_value"].get<int>());
    samples += o["samples"].get<int>();
    weighted += o["samples"].get<int>() * o["mask_iou_mean"].get<double>();
  }
  EXPECT_EQ(matched.size(), 5u);
  EXPECT_NEAR(weighted / samples, scores["mask_iou_mean"].get<double>(), 1e-9);
  // The table prints every class.
  const CliResult table = RunCli({"eval", "labels", scene.string()});
  for (const char* name : {"box", "bottle", "pole", "pouf", "stool", "all"})
    EXPECT_NE(table.out.find(name), std::string::npos) << table.out;

  // A cap of 1000 voxel faces per box re-fuses every box coarser, at sqrt(area / 1000) (a few
  // centimetres here), and the labels stay close.
  const fs::path capped = CopyScene("capped");
  ASSERT_EQ(RunCli({"label", capped.string(), "--fine-cells", "1000", "-q"}).exit_code, 0);
  const nlohmann::json capped_report = ReadJson(capped / "labels" / "label_report.json");
  for (const nlohmann::json& v : capped_report["geometry"]["fine_voxel_size_m_per_box"])
    EXPECT_GT(v.get<double>(), 0.004) << capped_report["geometry"].dump();
  EXPECT_LT(capped_report["geometry"]["fine_triangles"].get<int>(),
            report["geometry"]["fine_triangles"].get<int>() / 2);
  const nlohmann::json capped_scores =
      nlohmann::json::parse(RunCli({"eval", "labels", capped.string(), "--json"}).out);
  std::printf("capped at 1000 faces: mask IoU %.3f\n",
              capped_scores["mask_iou_mean"].get<double>());
  EXPECT_GT(capped_scores["mask_iou_mean"].get<double>(),
            scores["mask_iou_mean"].get<double>() - 0.1);

  // The paper's plain rule (every triangle in the box) scores clearly lower.
  const fs::path plain = CopyScene("plain");
  ASSERT_EQ(
      RunCli({"label", plain.string(), "--no-refine", "--no-support-removal", "-q"}).exit_code, 0);
  const nlohmann::json plain_scores =
      nlohmann::json::parse(RunCli({"eval", "labels", plain.string(), "--json"}).out);
  EXPECT_LT(plain_scores["mask_iou_mean"].get<double>(),
            scores["mask_iou_mean"].get<double>() - 0.05);

  // The paper's method as the benchmarks run it: its own mesh (here ours, copied elsewhere),
  // two-of-three-vertices ownership, scored on its amodal boxes.
  const fs::path paper = CopyScene("paper");
  const fs::path mesh = work_.path() / "paper-mesh.ply";
  fs::copy_file(paper / "scene" / "integrated.ply", mesh);
  ASSERT_EQ(
      RunCli({"label", paper.string(), "--mesh", mesh.string(), "--paper-rule", "-q"}).exit_code,
      0);
  const nlohmann::json paper_report = ReadJson(paper / "labels" / "label_report.json");
  EXPECT_TRUE(paper_report["geometry"]["paper_rule"].get<bool>());
  EXPECT_FALSE(paper_report["geometry"]["refine"].get<bool>());
  EXPECT_EQ(paper_report["geometry"]["mesh"], mesh.string());
  const nlohmann::json paper_masks =
      nlohmann::json::parse(RunCli({"eval", "labels", paper.string(), "--json"}).out);
  const nlohmann::json paper_amodal = nlohmann::json::parse(
      RunCli({"eval", "labels", paper.string(), "--amodal-boxes", "--json"}).out);
  EXPECT_EQ(paper_masks["mask_iou_mean"], paper_amodal["mask_iou_mean"]);
  EXPECT_NE(paper_masks["box_iou_mean"], paper_amodal["box_iou_mean"]);
  EXPECT_GT(paper_masks["mask_iou_mean"].get<double>(), 0.5);
  EXPECT_LT(paper_masks["mask_iou_mean"].get<double>(), scores["mask_iou_mean"].get<double>());
}

// The thin-part case at a small scale: one bare 1.5 cm pole seen from 1.5 m (synth's thin-pole
// layout, 960x720 colour, 40 frames, the true poses), about seven colour pixels but one or two
// depth pixels wide. The re-fusion keeps it whole and the colour snap puts its outline on the
// colour edges; without the snap the outline is the depth's.
TEST(LabelThinPart, APoleTwoDepthPixelsWideKeepsItsPixels) {
  TempDir dir;
  const fs::path cap = dir.path() / "cap", scene = dir.path() / "ds" / "cap";
  ASSERT_EQ(RunCli({"synth", cap.string(), "--preset", "clutter", "--layout", "thin-pole", "--seed",
                    "5", "--frames", "40", "--width", "960", "--height", "720", "-q"})
                .exit_code,
            0);
  ASSERT_EQ(RunCli({"import", cap.string(), "--out", (dir.path() / "ds").string(), "-q"}).exit_code,
            0);
  fs::copy_file(scene / "ground_truth" / "frames.csv", scene / "frames.csv",
                fs::copy_options::overwrite_existing);
  ASSERT_EQ(RunCli({"integrate", scene.string(), "--skip-mapping", "--voxel-size", "0.01", "-q"})
                .exit_code,
            0);
  auto pole_iou = [&](const std::vector<std::string>& extra) {
    std::vector<std::string> args = {"label", scene.string(), "-q"};
    args.insert(args.end(), extra.begin(), extra.end());
    EXPECT_EQ(RunCli(args).exit_code, 0);
    const nlohmann::json scores =
        nlohmann::json::parse(RunCli({"eval", "labels", scene.string(), "--json"}).out);
    EXPECT_EQ(scores["objects"].size(), 1u);
    return scores["mask_iou_mean"].get<double>();
  };
  const double unsnapped = pole_iou({"--colour-snap", "0"});
  const nlohmann::json report = ReadJson(scene / "labels" / "label_report.json");
  EXPECT_FALSE(report["colour_snap"]["applied"].get<bool>());
  const double snapped = pole_iou({});
  const nlohmann::json snapped_report = ReadJson(scene / "labels" / "label_report.json");
  EXPECT_TRUE(snapped_report["colour_snap"]["applied"].get<bool>());
  EXPECT_TRUE(snapped_report["colour_snap"]["between_objects"].get<bool>());
  EXPECT_GT(snapped_report["seconds"]["thread_seconds_colour"].get<double>(), 0.0);
  std::printf("pole mask IoU: %.3f snapped, %.3f as the depth draws it\n", snapped, unsnapped);
  EXPECT_GT(snapped, 0.9);
  EXPECT_GT(snapped, unsnapped + 0.05);
}

TEST_F(LabelE2E, FramesAndEverySelectFrames) {
  const fs::path scene = CopyScene("some");
  ASSERT_EQ(
      RunCli({"label", scene.string(), "--frames", "0-9,40", "--every", "2", "--no-refine", "-q"})
          .exit_code,
      0);
  std::set<std::string> stems;
  for (const auto& e : fs::directory_iterator(scene / "labels" / "bbox_2d"))
    stems.insert(e.path().stem().string());
  EXPECT_EQ(stems,
            (std::set<std::string>{"000000", "000002", "000004", "000006", "000008", "000040"}));
}

TEST_F(LabelE2E, CocoReadsBackToTheMasks) {
  const fs::path scene = Scene();
  const fs::path out = work_.path() / "coco";
  ASSERT_EQ(RunCli({"export", scene.parent_path().string(), "--format", "coco", "--out",
                    out.string(), "--every", "10", "-q"})
                .exit_code,
            0);
  const nlohmann::json coco = ReadJson(out / "annotations" / "instances_train.json");
  ASSERT_EQ(coco["images"].size(), 6u);
  std::set<long long> image_ids, annotation_ids;
  std::map<long long, std::string> file_of;
  for (const auto& im : coco["images"]) {
    EXPECT_TRUE(image_ids.insert(im["id"].get<long long>()).second);
    EXPECT_EQ(im["width"], 320);
    EXPECT_EQ(im["height"], 240);
    EXPECT_TRUE(fs::exists(out / "images" / "train" / im["file_name"].get<std::string>()));
    file_of[im["id"]] = im["file_name"];
  }
  std::map<int, std::string> categories;
  for (const auto& c : coco["categories"]) categories[c["id"]] = c["name"];
  EXPECT_EQ(categories.size(), 5u);
  EXPECT_EQ(categories[1], "box");
  ASSERT_GE(coco["annotations"].size(), 20u);
  for (const auto& a : coco["annotations"]) {
    EXPECT_TRUE(annotation_ids.insert(a["id"].get<long long>()).second);
    ASSERT_TRUE(image_ids.count(a["image_id"].get<long long>()));
    EXPECT_TRUE(categories.count(a["category_id"].get<int>()));
    EXPECT_EQ(a["iscrowd"], 0);
    const auto& seg = a["segmentation"];
    ASSERT_EQ(seg["size"][0], 240);
    ASSERT_EQ(seg["size"][1], 320);
    const cv::Mat mask = DecodeCocoRle(seg["counts"].get<std::string>(), 240, 320);
    // The mask is exactly that instance's pixels in the PNG.
    const std::string file = file_of[a["image_id"].get<long long>()];
    const std::string stem = file.substr(file.size() - 10, 6);
    const cv::Mat instance = ReadDepthPng(scene / "labels" / "instance" / (stem + ".png"));
    cv::Mat expected = instance == (a["instance"].get<int>() + 1);
    EXPECT_EQ(cv::countNonZero(expected != (mask * 255)), 0);
    EXPECT_EQ(a["area"].get<long long>(), cv::countNonZero(mask));
    const cv::Rect r = cv::boundingRect(mask);
    EXPECT_EQ(a["bbox"], nlohmann::json({r.x, r.y, r.width, r.height}));
  }
}

TEST_F(LabelE2E, YoloAndBopFollowTheirSpecs) {
  const fs::path scene = Scene();
  const fs::path yolo = work_.path() / "yolo", seg = work_.path() / "seg",
                 bop = work_.path() / "bop";
  ASSERT_EQ(RunCli({"export", scene.string(), "--format", "yolo", "--out", yolo.string(), "--every",
                    "20", "-q"})
                .exit_code,
            0);
  ASSERT_EQ(RunCli({"export", scene.string(), "--format", "yolo-seg", "--out", seg.string(),
                    "--every", "20", "-q"})
                .exit_code,
            0);
  ASSERT_EQ(RunCli({"export", scene.string(), "--format", "bop", "--out", bop.string(), "--every",
                    "20", "-q"})
                .exit_code,
            0);
  // dataset.yaml: path, train, val, names 0..4.
  const std::string yaml = ReadTextFile(yolo / "dataset.yaml");
  for (const char* key :
       {"\npath: ", "\ntrain: images/train", "\nval: ", "\nnames:\n  0: 'box'", "\n  4: 'stool'"})
    EXPECT_NE(yaml.find(key), std::string::npos) << key << " in\n" << yaml;
  // Each image has a label file of lines "class cx cy w h", normalised, matching bbox_2d.
  const std::vector<std::string> lines =
      SplitLines(ReadTextFile(yolo / "labels" / "train" / "cap_000020.txt"));
  EXPECT_TRUE(fs::exists(yolo / "images" / "train" / "cap_000020.jpg"));
  int objects = 0;
  for (const std::string& line : lines) {
    if (line.empty()) continue;
    const std::vector<std::string> f = SplitWhitespace(line);
    ASSERT_EQ(f.size(), 5u) << line;
    EXPECT_LT(*ParseInt(f[0]), 5);
    for (int k = 1; k < 5; ++k) {
      EXPECT_GE(*ParseDouble(f[k]), 0.0);
      EXPECT_LE(*ParseDouble(f[k]), 1.0);
    }
    ++objects;
  }
  int rows = -1;  // the header
  for (const std::string& line :
       SplitLines(ReadTextFile(scene / "labels" / "bbox_2d" / "000020.csv")))
    rows += !line.empty();
  EXPECT_EQ(objects, rows);
  // Segmentation: "class x1 y1 x2 y2 ...", at least 3 points, normalised.
  for (const std::string& line :
       SplitLines(ReadTextFile(seg / "labels" / "train" / "cap_000020.txt"))) {
    if (line.empty()) continue;
    const std::vector<std::string> f = SplitWhitespace(line);
    EXPECT_EQ(f.size() % 2, 1u);
    EXPECT_GE(f.size(), 7u);
    for (size_t k = 1; k < f.size(); ++k) EXPECT_LE(*ParseDouble(f[k]), 1.0);
  }
  // BOP: cam_K row-major, cam_R_m2c a rotation, cam_t_m2c in mm equal to bbox_3d's centre.
  const fs::path dir = bop / "train" / "000001";
  const nlohmann::json camera = ReadJson(dir / "scene_camera.json");
  const nlohmann::json gt = ReadJson(dir / "scene_gt.json");
  const nlohmann::json info = ReadJson(dir / "scene_gt_info.json");
  ASSERT_TRUE(camera.contains("20"));
  EXPECT_EQ(camera["20"]["cam_K"].size(), 9u);
  EXPECT_EQ(camera["20"]["cam_K"][8], 1.0);
  EXPECT_EQ(camera["20"]["cam_K"][1], 0.0);
  EXPECT_TRUE(fs::exists(dir / "rgb" / "000020.jpg"));
  const std::vector<std::string> b3 =
      SplitLines(ReadTextFile(scene / "labels" / "bbox_3d" / "000020.csv"));
  ASSERT_EQ(gt["20"].size(), info["20"].size());
  ASSERT_GE(gt["20"].size(), 1u);
  const std::vector<std::string> first = SplitFields(b3[1], ',');
  EXPECT_NEAR(gt["20"][0]["cam_t_m2c"][2].get<double>(), 1000 * *ParseDouble(first[4]), 1e-6);
  Eigen::Matrix3d R;
  for (int k = 0; k < 9; ++k) R(k / 3, k % 3) = gt["20"][0]["cam_R_m2c"][k];
  EXPECT_LT((R * R.transpose() - Eigen::Matrix3d::Identity()).norm(), 1e-9);
  EXPECT_GE(gt["20"][0]["obj_id"].get<int>(), 1);
  const auto& i0 = info["20"][0];
  EXPECT_EQ(i0["bbox_visib"].size(), 4u);
  EXPECT_GT(i0["visib_fract"].get<double>(), 0.0);
  EXPECT_LE(i0["visib_fract"].get<double>(), 1.0);
  EXPECT_TRUE(fs::exists(dir / "mask_visib" / "000020_000000.png"));
  // BOP is complete: each object's model (mm, box frame) with its models_info, depth at the colour
  // size, and whole-object masks that hold the visible ones.
  const nlohmann::json models = ReadJson(bop / "models" / "models_info.json");
  const int obj = gt["20"][0]["obj_id"].get<int>();
  const nlohmann::json& model = models[std::to_string(obj)];
  EXPECT_TRUE(fs::exists(bop / "models" / ("obj_" + FrameStem(obj) + ".ply")));
  const double dims_mm = gt["20"][0]["box_dimensions_mm"][0].get<double>();
  EXPECT_GT(model["diameter"].get<double>(), 0.3 * dims_mm);
  // The object's own triangles: those crossing a box face reach out by up to a fine voxel (3 mm).
  EXPECT_LE(model["size_x"].get<double>(), dims_mm + 6.0);
  EXPECT_GE(model["min_x"].get<double>(), -0.5 * dims_mm - 3.0);
  const cv::Mat depth = ReadDepthPng(dir / "depth" / "000020.png", 320, 240);
  EXPECT_GT(cv::countNonZero(depth), 320 * 240 / 2);
  EXPECT_EQ(camera["20"]["depth_scale"], 1.0);
  for (size_t g = 0; g < gt["20"].size(); ++g) {
    const std::string name = "000020_" + FrameStem(static_cast<int>(g)) + ".png";
    const cv::Mat visib = ReadGrayPng(dir / "mask_visib" / name, 320, 240);
    const cv::Mat whole = ReadGrayPng(dir / "mask" / name, 320, 240);
    const int visible = cv::countNonZero(visib);
    EXPECT_GE(cv::countNonZero(whole), visible) << name;
    EXPECT_GE(cv::countNonZero(visib & whole), 0.95 * visible) << name;
    EXPECT_GE(info["20"][g]["px_count_all"].get<int>(), info["20"][g]["px_count_visib"].get<int>());
  }
}

TEST_F(LabelE2E, YoloPoseKeypointsAndAMovedDatasetExportsTheSame) {
  const fs::path scene = CopyScene("kp");
  nlohmann::json a = ReadJson(scene / "annotations.json");
  for (int b = 0; b < 2; ++b) {
    const auto& box = a["bounding_boxes"][b];
    a["keypoints"].push_back({{"class_id", box["class_id"]}, {"position", box["position"]}});
  }
  testing::WriteText(scene / "annotations.json", a.dump());
  ASSERT_EQ(RunCli({"label", scene.string(), "--every", "20", "--no-refine", "-q"}).exit_code, 0);
  const nlohmann::json report = ReadJson(scene / "labels" / "label_report.json");
  EXPECT_EQ(report["annotations"], "annotations.json");
  const fs::path pose = work_.path() / "pose";
  const CliResult r =
      RunCli({"export", scene.string(), "--format", "yolo-pose", "--out", pose.string(), "-q"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(ReadTextFile(pose / "dataset.yaml").find("\nkpt_shape: [1, 3]\n"), std::string::npos);
  int with_keypoint = 0;
  for (const auto& e : fs::directory_iterator(pose / "labels" / "train")) {
    for (const std::string& line : SplitLines(ReadTextFile(e.path()))) {
      if (line.empty()) continue;
      const std::vector<std::string> f = SplitWhitespace(line);
      ASSERT_EQ(f.size(), 5u + 3u) << line;  // class, box, one keypoint (x y v)
      const int v = static_cast<int>(*ParseInt(f[7]));
      EXPECT_TRUE(v == 0 || v == 1 || v == 2) << line;
      if (v > 0) ++with_keypoint;
      for (int k = 5; k < 7; ++k) EXPECT_LE(*ParseDouble(f[k]), 1.0);
    }
  }
  EXPECT_GT(with_keypoint, 0);
  // A scene without keypoints has nothing for yolo-pose.
  testing::ExpectInputError(RunCli({"export", Scene().string(), "--format", "yolo-pose", "--out",
                                    (work_.path() / "none").string()}),
                            "instances.json", "keypoints");
  EXPECT_FALSE(fs::exists(work_.path() / "none"));
  // The dataset moved to another folder exports the same files.
  const fs::path before = work_.path() / "before", after = work_.path() / "after";
  ASSERT_EQ(RunCli({"export", scene.string(), "--format", "coco", "--out", before.string(), "-q"})
                .exit_code,
            0);
  fs::rename(work_.path() / "ds", work_.path() / "moved");
  ASSERT_EQ(RunCli({"export", (work_.path() / "moved" / "kp").string(), "--format", "coco", "--out",
                    after.string(), "-q"})
                .exit_code,
            0);
  EXPECT_EQ(ReadTextFile(before / "annotations" / "instances_train.json"),
            ReadTextFile(after / "annotations" / "instances_train.json"));
}

TEST_F(LabelE2E, SemanticExportAndSplitsAndReport) {
  const fs::path scene = CopyScene("b");
  testing::CopyTree(Scene(), scene.parent_path() / "a");
  const fs::path out = work_.path() / "sem";
  ASSERT_EQ(
      RunCli({"export", scene.parent_path().string(), "--format", "semantic", "--out", out.string(),
              "--val", "b", "--every", "30", "--min-visible-fraction", "0.5", "-q"})
          .exit_code,
      0);
  EXPECT_TRUE(fs::exists(out / "train" / "masks" / "a_000030.png"));
  EXPECT_TRUE(fs::exists(out / "val" / "masks" / "b_000030.png"));
  const cv::Mat mask = ReadGrayPng(out / "val" / "masks" / "b_000030.png", 320, 240);
  double max_value = 0;
  cv::minMaxLoc(mask, nullptr, &max_value);
  EXPECT_GE(max_value, 1);
  EXPECT_LE(max_value, 5);
  const nlohmann::json report = ReadJson(out / "export_report.json");
  EXPECT_EQ(report["images"], 4);
  EXPECT_EQ(report["scenes"][1]["split"], "val");
  EXPECT_TRUE(report["objects_per_class"].contains("stool"));
  // A non-empty output folder is refused, and replaced with --overwrite.
  testing::ExpectInputError(
      RunCli({"export", scene.string(), "--format", "coco", "--out", out.string()}), out.string(),
      "--overwrite");
  EXPECT_TRUE(fs::exists(out / "export_report.json"));
  ASSERT_EQ(RunCli({"export", scene.string(), "--format", "coco", "--out", out.string(),
                    "--overwrite", "-q"})
                .exit_code,
            0);
  EXPECT_TRUE(fs::exists(out / "annotations" / "instances_train.json"));
  EXPECT_FALSE(fs::exists(out / "train"));
}

TEST_F(LabelE2E, PreviewDrawsTheLabels) {
  const fs::path scene = Scene();
  const fs::path out = work_.path() / "preview";
  ASSERT_EQ(RunCli({"preview", scene.string(), "--frames", "0,30", "--out", out.string(), "--scale",
                    "1", "-q"})
                .exit_code,
            0);
  ASSERT_TRUE(fs::exists(out / "000030.jpg"));
  EXPECT_FALSE(fs::exists(out / "000010.jpg"));
  // Drawn pixels differ from the colour frame where the objects are, and not in a corner far away.
  const cv::Mat drawn = ReadColorImage(out / "000030.jpg", 320, 240);
  const cv::Mat color = ReadColorImage(scene / "color" / "000030.jpg", 320, 240);
  const cv::Mat instance = ReadDepthPng(scene / "labels" / "instance" / "000030.png");
  cv::Mat diff;
  cv::absdiff(drawn, color, diff);
  cv::cvtColor(diff, diff, cv::COLOR_BGR2GRAY);
  EXPECT_GT(cv::mean(diff, instance > 0)[0], 20.0);
  const fs::path mp4 = work_.path() / "preview.mp4";
  ASSERT_EQ(
      RunCli({"preview", scene.string(), "--every", "20", "--out", mp4.string(), "-q"}).exit_code,
      0);
  EXPECT_GT(fs::file_size(mp4), 1000u);
}

TEST_F(LabelE2E, BadInputGivesOneLineAndKeepsTheLabels) {
  const fs::path scene = CopyScene("bad");
  const fs::path annotations = scene / "annotations.json";
  const std::string good = ReadTextFile(annotations);
  nlohmann::json a = nlohmann::json::parse(good);

  a["bounding_boxes"][0]["dimensions"] = {0.2, 0.0, 0.2};
  testing::WriteText(annotations, a.dump());
  ExpectBadLabel(scene, annotations, "dimensions");
  a["bounding_boxes"][0]["dimensions"] = {0.2, -0.1, 0.2};
  testing::WriteText(annotations, a.dump());
  ExpectBadLabel(scene, annotations, "dimensions");

  a = nlohmann::json::parse(good);
  a["bounding_boxes"][1]["class_id"] = 17;
  a["bounding_boxes"][1]["instance_id"] = 17;
  testing::WriteText(annotations, a.dump());
  ExpectBadLabel(scene, annotations, "class_id 17 is not in");

  testing::WriteText(annotations, R"({"bounding_boxes": []})");
  ExpectBadLabel(scene, annotations, "not annotated");
  testing::WriteText(annotations, good);

  // Options.
  ExpectBadLabel(scene, "--every", "expected", {"--every", "0"});
  ExpectBadLabel(scene, "--fine-voxel", "expected", {"--fine-voxel", "0.5"});
  ExpectBadLabel(scene, "--frames", "not in", {"--frames", "500"});
  ExpectBadLabel(scene, "--frames", "ranges", {"--frames", "3-x"});
  ExpectBadLabel(scene, "--depth-check", "paper", {"--paper-rule", "--depth-check", "0.05"});
  ExpectBadLabel(scene, "--reach-max", "expected", {"--reach", "0.05", "--reach-max", "0.03"});
  ExpectBadLabel(scene, "--crease-weight", "expected", {"--crease-weight", "nan"});
  ExpectBadLabel(scene, "--segment-inside", "expected", {"--segment-inside", "2"});
  ExpectBadLabel(scene, "--segment-level", "expected", {"--segment-level", "-1"});
  ExpectBadLabel(scene, "--ownership", "", {"--ownership", "cage"});
  ExpectBadLabel(scene, "--edge-filter", "", {"--edge-filter", "sometimes"});
  ExpectBadLabel(scene, (scene / "none.ply").string(), "expected a triangle mesh",
                 {"--mesh", (scene / "none.ply").string()});

  // A trajectory with a pose too few, then none; a missing mesh; a missing colour frame.
  const fs::path log = scene / "scene" / "trajectory.log";
  std::vector<Rigid3d> poses = ReadTrajectoryLog(log);
  const std::vector<Rigid3d> all_poses = poses;
  poses.pop_back();
  WriteTrajectoryLog(log, poses);
  ExpectBadLabel(scene, log, "expected 60 poses");
  fs::remove(log);
  ExpectBadLabel(scene, log, "run it first");
  WriteTrajectoryLog(log, all_poses);
  const fs::path mesh = scene / "scene" / "integrated.ply";
  fs::rename(mesh, scene / "mesh.ply");
  ExpectBadLabel(scene, mesh, "run it first");
  fs::rename(scene / "mesh.ply", mesh);
  fs::rename(scene / "color" / "000007.jpg", scene / "000007.jpg");
  ExpectBadLabel(scene, scene / "color", "000007");
  fs::rename(scene / "000007.jpg", scene / "color" / "000007.jpg");

  // A quaternion that is not unit length is normalised with a warning naming the box.
  a = nlohmann::json::parse(good);
  a["bounding_boxes"][2]["orientation"] = {{"w", 2.0}, {"x", 0.0}, {"y", 0.0}, {"z", 0.0}};
  testing::WriteText(annotations, a.dump());
  const CliResult r = RunCli({"label", scene.string(), "--every", "30", "--no-refine"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("warning"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("bounding_boxes[2]"), std::string::npos) << r.err;

  // export: a bbox_2d row whose class is nowhere in the dataset names the file and the row.
  const fs::path csv = scene / "labels" / "bbox_2d" / "000000.csv";
  testing::ReplaceCsvField(csv, 1, 1, "17");
  testing::ExpectInputError(RunCli({"export", scene.string(), "--format", "coco", "--out",
                                    (work_.path() / "coco-bad").string()}),
                            csv.string(), "class_id 17");
  EXPECT_FALSE(fs::exists(work_.path() / "coco-bad"));
}

}  // namespace
}  // namespace scenelabel

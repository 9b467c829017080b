#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include "scenelabel/io/image_io.h"
#include "scenelabel/io/ply_io.h"
#include "scenelabel/labels/colour_snap.h"
#include "scenelabel/labels/frame_labeler.h"
#include "scenelabel/labels/label_files.h"
#include "scenelabel/labels/label_scene.h"
#include "scenelabel/labels/mask_islands.h"
#include "scenelabel/labels/object_geometry.h"
#include "scenelabel/util/error.h"
#include "scenelabel/util/fs.h"
#include "scenelabel/util/text.h"
#include "testing/meshes.h"
#include "testing/testing.h"

namespace scenelabel {
namespace {

// A closed axis-aligned cuboid [lo, hi] as 12 triangles.
void AddCuboid(Mesh* mesh, const Eigen::Vector3f& lo, const Eigen::Vector3f& hi) {
  const int base = static_cast<int>(mesh->vertices.size());
  for (int i = 0; i < 8; ++i)
    mesh->vertices.emplace_back(i & 1 ? hi.x() : lo.x(), i & 2 ? hi.y() : lo.y(),
                                i & 4 ? hi.z() : lo.z());
  const int faces[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                           {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& f : faces) {
    mesh->triangles.emplace_back(base + f[0], base + f[1], base + f[2]);
    mesh->triangles.emplace_back(base + f[0], base + f[2], base + f[3]);
  }
}

BoxAnnotation Box(int class_id, const Eigen::Vector3d& center, const Eigen::Vector3d& dims) {
  BoxAnnotation b;
  b.class_id = class_id;
  b.box.center = center;
  b.box.dimensions = dims;
  return b;
}

// Camera at the origin looking down +z; 64x48, f = 40: pixel centre (u, v) looks along
// ((u - 31.5) / 40, (v - 23.5) / 40, 1), so no pixel centre lies on an edge of the scene below.
PinholeCamera Camera() {
  PinholeCamera c;
  c.width = 64;
  c.height = 48;
  c.fx = c.fy = 40;
  c.cx = 31.5;
  c.cy = 23.5;
  return c;
}

class FrameLabelerGolden : public ::testing::Test {
 protected:
  void SetUp() override {
    // A: front face z = 2, x in [-0.3, 0.1], y in [-0.2, 0.2] -> columns 26..33, rows 20..27.
    AddCuboid(&scene_, {-0.3f, -0.2f, 2.0f}, {0.1f, 0.2f, 2.4f});
    // B, behind A: front face z = 3, x in [-0.05, 0.45], y in [-0.25, 0.15] -> columns 31..37,
    // rows 21..25, of which A hides columns 31..33.
    AddCuboid(&scene_, {-0.05f, -0.25f, 3.0f}, {0.45f, 0.15f, 3.5f});
    annotations_.boxes.push_back(Box(3, {-0.1, 0.0, 2.2}, {0.42, 0.42, 0.42}));
    annotations_.boxes.push_back(Box(5, {0.2, -0.05, 3.25}, {0.52, 0.42, 0.52}));
    KeypointAnnotation k;
    k.class_id = 5;
    k.position = {0.4, 0.0, 3.0};  // on B's front face, in view
    annotations_.keypoints.push_back(k);
    k.position = {0.0, 0.0, 3.0};  // on B's front face, behind A
    annotations_.keypoints.push_back(k);
    k.position = {0.0, 0.0, -1.0};  // behind the camera
    annotations_.keypoints.push_back(k);
  }
  Mesh scene_;
  Annotations annotations_;
};

TEST_F(FrameLabelerGolden, MasksBoxesCornersAndKeypointsAreWhatGeometrySays) {
  const FrameLabeler labeler(scene_, annotations_);
  const PinholeCamera cam = Camera();
  const FrameLabels labels = labeler.Label(cam, Rigid3d());
  ASSERT_EQ(labels.instance.type(), CV_16UC1);
  for (int v = 0; v < cam.height; ++v) {
    for (int u = 0; u < cam.width; ++u) {
      int expected = 0;
      if (u >= 26 && u <= 33 && v >= 20 && v <= 27)
        expected = 1;
      else if (u >= 31 && u <= 37 && v >= 21 && v <= 25)
        expected = 2;
      EXPECT_EQ(labels.instance.at<uint16_t>(v, u), expected) << "pixel " << u << "," << v;
    }
  }
  ASSERT_EQ(labels.boxes.size(), 2u);
  const BoxLabel& a = labels.boxes[0];
  EXPECT_EQ(a.instance, 0);
  EXPECT_EQ(a.class_id, 3);
  EXPECT_EQ(a.visible_pixels, 64);
  EXPECT_EQ(a.visible_box.x_min, 26);
  EXPECT_EQ(a.visible_box.x_max, 34);  // max exclusive
  EXPECT_EQ(a.visible_box.y_min, 20);
  EXPECT_EQ(a.visible_box.y_max, 28);
  EXPECT_DOUBLE_EQ(a.visible_fraction, 1.0);
  EXPECT_FALSE(a.truncated);
  const BoxLabel& b = labels.boxes[1];
  EXPECT_EQ(b.class_id, 5);
  EXPECT_EQ(b.visible_pixels, 4 * 5);
  EXPECT_EQ(b.amodal_pixels, 7 * 5);
  EXPECT_DOUBLE_EQ(b.visible_fraction, 20.0 / 35.0);
  EXPECT_EQ(b.visible_box.x_min, 34);
  EXPECT_EQ(b.visible_box.x_max, 38);
  EXPECT_EQ(b.visible_box.y_min, 21);
  EXPECT_EQ(b.visible_box.y_max, 26);
  EXPECT_EQ(b.amodal_box.x_min, 31);
  EXPECT_EQ(b.amodal_box.x_max, 38);
  // The 3D box in the camera frame (identity pose) and its projected corners.
  EXPECT_LT((a.camera_from_box.translation - Eigen::Vector3d(-0.1, 0.0, 2.2)).norm(), 1e-12);
  EXPECT_NEAR(a.corners[0].x(), 31.5 + 40 * -0.31 / 1.99, 1e-9);  // corner (-, -, -)
  EXPECT_NEAR(a.corners[0].y(), 23.5 + 40 * -0.21 / 1.99, 1e-9);
  EXPECT_NEAR(a.corners[7].x(), 31.5 + 40 * 0.11 / 2.41, 1e-9);  // corner (+, +, +)
  EXPECT_NEAR(a.corner_depths[7], 2.41, 1e-12);
  // Keypoints.
  ASSERT_EQ(labels.keypoints.size(), 3u);
  EXPECT_TRUE(labels.keypoints[0].in_image);
  EXPECT_TRUE(labels.keypoints[0].visible);
  EXPECT_NEAR(labels.keypoints[0].pixel.x(), 31.5 + 40 * 0.4 / 3.0, 1e-9);
  EXPECT_NEAR(labels.keypoints[0].depth, 3.0, 1e-12);
  EXPECT_TRUE(labels.keypoints[1].in_image);
  EXPECT_FALSE(labels.keypoints[1].visible);  // hidden by A
  EXPECT_FALSE(labels.keypoints[2].in_image);
  EXPECT_FALSE(labels.keypoints[2].visible);
}

TEST_F(FrameLabelerGolden, TruncationAndAbsentObjects) {
  const FrameLabeler labeler(scene_, annotations_);
  // Moved 1.4 m to +x: A's front face spans u = -2.5..5.5 and leaves the image; B stays inside.
  FrameLabels labels =
      labeler.Label(Camera(), Rigid3d(Eigen::Quaterniond::Identity(), {1.4, 0, 0}));
  ASSERT_EQ(labels.boxes.size(), 2u);
  EXPECT_TRUE(labels.boxes[0].truncated);
  EXPECT_EQ(labels.boxes[0].visible_box.x_min, 0);
  EXPECT_FALSE(labels.boxes[1].truncated);
  // Looking the other way: no object is visible, so no entry and an empty mask.
  labels = labeler.Label(
      Camera(), Rigid3d(Eigen::Quaterniond(Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitY())),
                        Eigen::Vector3d::Zero()));
  EXPECT_TRUE(labels.boxes.empty());
  EXPECT_EQ(cv::countNonZero(labels.instance), 0);
}

TEST_F(FrameLabelerGolden, SmallestBoxWinsWhereBoxesOverlap) {
  // A big box around everything, listed first: A's and B's pixels still go to A and B.
  annotations_.boxes.insert(annotations_.boxes.begin(), Box(9, {0, 0, 2.7}, {2, 2, 2}));
  const FrameLabeler labeler(scene_, annotations_);
  const FrameLabels labels = labeler.Label(Camera(), Rigid3d());
  EXPECT_EQ(labels.instance.at<uint16_t>(24, 30), 2);  // A, now the second box
  EXPECT_EQ(labels.instance.at<uint16_t>(23, 36), 3);  // B
  EXPECT_EQ(labels.boxes.size(), 2u);                  // the big box owns no pixel
}

TEST_F(FrameLabelerGolden, TriangleStraddlingABoxFaceIsSplitAtTheFace) {
  // A box that takes only the left half of A (x < -0.1): the front face's triangles cross its
  // side, and only pixels whose hit point is inside belong to it.
  annotations_.boxes = {Box(1, {-0.2, 0.0, 2.2}, {0.2, 0.42, 0.42})};
  const FrameLabeler labeler(scene_, annotations_);
  const FrameLabels labels = labeler.Label(Camera(), Rigid3d());
  // x = 2 (u - 31.5) / 40 < -0.1  <=>  u < 29.5: columns 26..29.
  for (int u = 20; u < 40; ++u) {
    EXPECT_EQ(labels.instance.at<uint16_t>(24, u), u >= 26 && u <= 29 ? 1 : 0) << u;
  }
}

TEST_F(FrameLabelerGolden, ThePapersRuleTakesWholeTrianglesWithTwoVerticesInside) {
  // One quad (two triangles) at z = 2 from x = -0.2 to 0.2; a box holding x < 0.1: the triangle
  // with two of its corners inside is the box's, whole (not cut at x = 0.1), the other is not.
  Mesh quad;
  quad.vertices = {
      {-0.2f, -0.2f, 2.0f}, {0.2f, -0.2f, 2.0f}, {0.2f, 0.2f, 2.0f}, {-0.2f, 0.2f, 2.0f}};
  quad.triangles = {{0, 1, 3}, {1, 2, 3}};  // {0,1,3}: two corners at x = -0.2; {1,2,3}: one
  Annotations boxes;
  boxes.boxes = {Box(1, {-0.075, 0.0, 2.0}, {0.35, 0.5, 0.1})};  // x in [-0.25, 0.1]
  const LabelMesh paper = PaperLabelMesh(quad, boxes);
  EXPECT_EQ(paper.owner, (std::vector<int32_t>{0, -1}));
  // Two boxes holding the same two vertices: the smaller wins.
  boxes.boxes.push_back(Box(2, {-0.1, 0.0, 2.0}, {0.25, 0.45, 0.05}));
  EXPECT_EQ(PaperLabelMesh(quad, boxes).owner, (std::vector<int32_t>{1, -1}));
  boxes.boxes.pop_back();
  FrameLabeler clipped(PaperLabelMesh(quad, boxes), boxes);
  FrameLabeler whole(PaperLabelMesh(quad, boxes), boxes);
  whole.SetClipToBox(false);
  const cv::Mat a = clipped.Label(Camera(), Rigid3d()).instance;
  const cv::Mat b = whole.Label(Camera(), Rigid3d()).instance;
  // Row 20 is y = -0.175, where the owned triangle reaches x = 0.175 (the diagonal x = -y), past
  // the box's face at x = 0.1: whole triangles draw x in (0.1, 0.175), cut ones stop at 0.1.
  int clipped_pixels = 0, whole_pixels = 0;
  for (int u = 0; u < 64; ++u) {
    clipped_pixels += a.at<uint16_t>(20, u) == 1;
    whole_pixels += b.at<uint16_t>(20, u) == 1;
    const double x = 2.0 * (u - 31.5) / 40.0;
    if (x > 0.1 && x < 0.17) {
      EXPECT_EQ(a.at<uint16_t>(20, u), 0) << u;
      EXPECT_EQ(b.at<uint16_t>(20, u), 1) << u;
    }
  }
  EXPECT_GT(whole_pixels, clipped_pixels);
}

TEST_F(FrameLabelerGolden, LabelFilesFollowFormatsAndReadBack) {
  const FrameLabeler labeler(scene_, annotations_);
  const FrameLabels labels = labeler.Label(Camera(), Rigid3d());
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("scenelabel-labels-" + std::to_string(::getpid()));
  const LabelsLayout layout(dir);
  for (const std::filesystem::path& sub : layout.FrameDirs(false)) CreateDirectories(sub);
  WriteFrameLabelFiles(layout, "000042", labels, annotations_);
  ASSERT_EQ(LabelledFrames(dir).size(), 1u);
  EXPECT_EQ(LabelledFrames(dir)[0].frame, 42);
  // Instance PNG: uint16, k + 1; semantic PNG: uint8, class_id + 1.
  const cv::Mat instance = ReadDepthPng(dir / "instance" / "000042.png");
  EXPECT_EQ(cv::countNonZero(instance != labels.instance), 0);
  const cv::Mat semantic = ReadGrayPng(dir / "semantic" / "000042.png");
  EXPECT_EQ(semantic.at<uint8_t>(24, 30), 3 + 1);  // A, class 3
  EXPECT_EQ(semantic.at<uint8_t>(23, 36), 5 + 1);  // B, class 5
  EXPECT_EQ(semantic.at<uint8_t>(0, 0), 0);
  // bbox_2d: the fixed first six columns, then ours; read back equal.
  const std::string csv = ReadTextFile(dir / "bbox_2d" / "000042.csv");
  EXPECT_EQ(csv.rfind("instance,class_id,x_min,y_min,x_max,y_max,", 0), 0u);
  const std::vector<Bbox2dRow> rows = ReadBbox2dCsv(dir / "bbox_2d" / "000042.csv");
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[1].instance, 1);
  EXPECT_EQ(rows[1].class_id, 5);
  EXPECT_EQ(rows[1].visible.x_min, 34);
  EXPECT_EQ(rows[1].visible.x_max, 38);
  EXPECT_EQ(rows[1].amodal.x_min, 31);
  EXPECT_EQ(rows[1].visible_pixels, 20);
  EXPECT_NEAR(rows[1].visible_fraction, 20.0 / 35.0, 1e-12);
  // bbox_3d: one row per visible box, 12 + 16 fields.
  const std::vector<std::string> b3 = SplitLines(ReadTextFile(dir / "bbox_3d" / "000042.csv"));
  ASSERT_EQ(b3.size(), 3u);
  EXPECT_EQ(b3[0], Bbox3dHeader());
  EXPECT_EQ(SplitFields(b3[1], ',').size(), 28u);
  EXPECT_EQ(SplitFields(b3[1], ',')[4], "2.2");  // z of A's centre in the camera
  // keypoints: those in the image, with their visibility.
  const std::vector<std::string> kp = SplitLines(ReadTextFile(dir / "keypoints" / "000042.csv"));
  ASSERT_EQ(kp.size(), 3u);
  EXPECT_EQ(kp[0], "index,class_id,u,v,depth,visible");
  EXPECT_EQ(SplitFields(kp[1], ',').back(), "1");
  EXPECT_EQ(SplitFields(kp[2], ',').back(), "0");
  // instances.json: value k + 1, class id and name, annotation index.
  DatasetMetadata metadata;
  ClassInfo box_class;
  box_class.class_id = 3;
  box_class.name = "box";
  metadata.classes.push_back(box_class);
  WriteInstancesJson(dir / "instances.json", annotations_, metadata);
  const nlohmann::json instances = nlohmann::json::parse(ReadTextFile(dir / "instances.json"));
  ASSERT_EQ(instances["instances"].size(), 2u);
  EXPECT_EQ(instances["instances"][0]["value"], 1);
  EXPECT_EQ(instances["instances"][0]["class_name"], "box");
  EXPECT_EQ(instances["instances"][1]["class_id"], 5);
  EXPECT_EQ(instances["instances"][1]["class_name"], "");
  const std::vector<LabelInstance> read = ReadInstancesJson(dir / "instances.json");
  ASSERT_EQ(read.size(), 2u);
  EXPECT_EQ(read[0].class_name, "box");
  EXPECT_EQ(read[1].annotation_index, 1);
  EXPECT_EQ(read[0].keypoints.size() + read[1].keypoints.size(),
            KeypointsPerBox(annotations_)[0].size() + KeypointsPerBox(annotations_)[1].size());
  // objects/: each box's own triangles, in its box frame (inside half its dimensions).
  CreateDirectories(layout.ObjectsDir());
  WriteObjectMeshes(layout, labeler.label_mesh(), annotations_);
  for (int k = 0; k < 2; ++k) {
    const Mesh object = ReadMesh(layout.ObjectMesh(k));
    ASSERT_FALSE(object.triangles.empty()) << k;
    const Eigen::Vector3d half = 0.5 * annotations_.boxes[k].box.dimensions;
    for (const Eigen::Vector3f& v : object.vertices)
      EXPECT_TRUE((v.cast<double>().cwiseAbs().array() <= half.array() + 0.05).all())
          << v.transpose();
  }
  // A malformed file names itself and the line.
  WriteFileAtomic(dir / "bad.csv", std::string(kBbox2dHeader) + "\n0,1,2\n");
  try {
    ReadBbox2dCsv(dir / "bad.csv");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.csv"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("line 2"), std::string::npos);
  }
  std::filesystem::remove_all(dir);
}

TEST(LabelOptions, DefaultsPassAndNestedFieldsAreNamed) {
  auto rejected = [](const LabelOptions& o) { return testing::FieldRejected(o); };
  LabelOptions o;
  EXPECT_EQ(rejected(o), "");
  o.fine.voxel_size = 0.5;
  EXPECT_EQ(rejected(o), "fine.voxel_size");
  o = LabelOptions();
  o.fine.min_weight = 0;
  EXPECT_EQ(rejected(o), "fine.min_weight");
  o = LabelOptions();
  o.support.max_normal_deg = 90;
  EXPECT_EQ(rejected(o), "support.max_normal_deg");
  o = LabelOptions();
  o.min_fitness = -0.1;
  EXPECT_EQ(rejected(o), "min_fitness");
  o = LabelOptions();
  o.paper_rule = true;
  EXPECT_EQ(rejected(o), "");
  o.depth_check_m = 0.05;  // the paper's method has no depth check
  EXPECT_EQ(rejected(o), "depth_check_m");
  o = LabelOptions();
  o.reach.reach_fraction = 2;
  EXPECT_EQ(rejected(o), "reach.reach_fraction");
  o = LabelOptions();
  o.support_surfaces.min_outside_fraction = -1;
  EXPECT_EQ(rejected(o), "support_surfaces.min_outside_fraction");
  o = LabelOptions();
  o.fine.thin_behind_voxels = 0.5;
  EXPECT_EQ(rejected(o), "fine.thin_behind_voxels");
  o = LabelOptions();
  o.fine.unowned_margin_m = -0.01;
  EXPECT_EQ(rejected(o), "fine.unowned_margin_m");
  o = LabelOptions();
  o.colour_snap.radius_px = 0;
  EXPECT_EQ(rejected(o), "colour_snap.radius_px");
  o = LabelOptions();
  o.specks.min_pixels = -1;
  EXPECT_EQ(rejected(o), "specks.min_pixels");
}

// Two blocks touching on a floor, as one welded surface (a fused mesh is one): A 40 x 30 x 40 cm,
// B 30 x 20 x 30 cm against A's +x side.
struct TouchingBlocks {
  struct Block {
    Eigen::Vector3f lo, hi;
    bool Holds(float x, float z) const {
      return x >= lo.x() && x <= hi.x() && z >= lo.z() && z <= hi.z();
    }
  };
  Block a{{-0.40f, 0.0f, -0.20f}, {0.0f, 0.30f, 0.20f}};
  Block b{{0.0f, 0.0f, -0.15f}, {0.30f, 0.20f, 0.15f}};

  Mesh Surface() const {
    return testing::HeightField(
        [this](float x, float z) {
          return a.Holds(x, z) ? a.hi.y() : b.Holds(x, z) ? b.hi.y() : 0;
        },
        [this](float x, float z) {
          return a.Holds(x, z)   ? Eigen::Vector3f(0.7f, 0.3f, 0.2f)
                 : b.Holds(x, z) ? Eigen::Vector3f(0.3f, 0.4f, 0.7f)
                                 : Eigen::Vector3f(0.5f, 0.5f, 0.5f);
        },
        -0.8f, 0.7f, -0.6f, 0.6f, 0.004f);
  }

  // The analytic mask: per pixel, the nearest of the floor and the two solid blocks along the
  // pixel centre's ray (1 = A, 2 = B, 0 = floor or nothing).
  cv::Mat Mask(const PinholeCamera& camera, const Rigid3d& world_from_camera) const {
    cv::Mat mask = cv::Mat::zeros(camera.height, camera.width, CV_16UC1);
    const Eigen::Matrix3d r = world_from_camera.rotation.toRotationMatrix();
    for (int row = 0; row < camera.height; ++row) {
      for (int col = 0; col < camera.width; ++col) {
        const Eigen::Vector3d o = world_from_camera.translation;
        const Eigen::Vector3d d = r * camera.Unproject({double(col), double(row)}, 1.0);
        double best = d.y() < 0 ? -o.y() / d.y() : 1e9;  // the floor y = 0
        int label = 0;
        for (int k = 0; k < 2; ++k) {
          const Block& blk = k == 0 ? a : b;
          double t0 = 0, t1 = 1e9;
          for (int i = 0; i < 3; ++i) {
            double u = (blk.lo[i] - o[i]) / d[i], v = (blk.hi[i] - o[i]) / d[i];
            if (u > v) std::swap(u, v);
            t0 = std::max(t0, u);
            t1 = std::min(t1, v);
          }
          if (t0 <= t1 && t0 < best) {
            best = t0;
            label = k + 1;
          }
        }
        mask.at<uint16_t>(row, col) = static_cast<uint16_t>(label);
      }
    }
    return mask;
  }
};

double MaskIou(const cv::Mat& a, const cv::Mat& b, int label) {
  const cv::Mat in_a = a == label, in_b = b == label;
  const double both = cv::countNonZero(in_a & in_b), either = cv::countNonZero(in_a | in_b);
  return either > 0 ? both / either : 0.0;
}

int Components(const cv::Mat& mask, int label) {
  cv::Mat components;
  return cv::connectedComponents(mask == label, components, 8) - 1;
}

// World from a camera at `eye` looking at `target` (+y up).
Rigid3d LookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target) {
  const Eigen::Vector3d z = (target - eye).normalized();
  const Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitY()).normalized();
  Eigen::Matrix3d r;
  r << x, z.cross(x), z;
  return Rigid3d(Eigen::Quaterniond(r), eye);
}

// The golden overlap test of issue 11: two touching objects, each user box reaching over the
// other and into the floor. Surface ownership gives each object its own whole surface (mask IoU
// >= 0.95 against the analytic mask, one connected component each) from every side.
TEST(SurfaceOwnership, TouchingObjectsInOverlappingBoxesGetTheirOwnSurfaces) {
  const TouchingBlocks scene;
  Annotations annotations;
  annotations.boxes.push_back(Box(1, {-0.19, 0.15, 0.0}, {0.46, 0.33, 0.44}));  // 6 cm over B
  annotations.boxes.push_back(Box(2, {0.13, 0.1, 0.0}, {0.40, 0.23, 0.33}));    // 7 cm over A
  const SupportSurfaceOptions support;
  FrameLabeler labeler(SurfaceLabelMesh(scene.Surface(), annotations, &support, {}), annotations);
  labeler.SetClipToBox(false);
  PinholeCamera camera;
  camera.width = 640;
  camera.height = 480;
  camera.fx = camera.fy = 525;
  camera.cx = 319.5;
  camera.cy = 239.5;
  for (const Eigen::Vector3d& eye :
       {Eigen::Vector3d(0.2, 1.0, 1.3), Eigen::Vector3d(-1.2, 0.9, 0.5),
        Eigen::Vector3d(1.3, 0.7, -0.4)}) {
    const Rigid3d pose = LookAt(eye, {-0.05, 0.12, 0.0});
    const cv::Mat truth = scene.Mask(camera, pose);
    const cv::Mat labels = labeler.Label(camera, pose).instance;
    for (int label : {1, 2}) {
      EXPECT_GE(MaskIou(truth, labels, label), 0.95)
          << "object " << label << " from " << eye.transpose();
      EXPECT_EQ(Components(labels, label), 1) << "object " << label << " from " << eye.transpose();
    }
  }
  // The smallest-box rule gives B the part of A inside B's box, and the floor to both.
  FrameLabeler boxes(scene.Surface(), annotations);
  const Rigid3d pose = LookAt({0.2, 1.0, 1.3}, {-0.05, 0.12, 0.0});
  const cv::Mat truth = scene.Mask(camera, pose), labels = boxes.Label(camera, pose).instance;
  EXPECT_LT(MaskIou(truth, labels, 1), 0.95);
  EXPECT_LT(MaskIou(truth, labels, 2), 0.95);
}

// A dark 14-pixel bar on a light wall, as a thin pole looks; the labels drawn from a coarse mesh
// are three pixels too wide on the left and two too narrow on the right.
struct SnapScene {
  cv::Mat bgr = cv::Mat(60, 80, CV_8UC3, cv::Scalar(190, 200, 210));
  FrameLabels labels;
  SnapScene() {
    bgr(cv::Rect(30, 5, 14, 50)).setTo(cv::Scalar(40, 30, 90));
    labels.instance = cv::Mat(60, 80, CV_16UC1, cv::Scalar(0));
    labels.instance(cv::Rect(27, 5, 15, 50)).setTo(1);
    BoxLabel box;
    box.instance = 0;
    box.visible_pixels = 15 * 50;
    box.amodal_pixels = box.visible_pixels;
    box.visible_box = {27, 5, 42, 55};
    box.amodal_box = box.visible_box;
    box.visible_fraction = 1.0;
    labels.boxes.push_back(box);
  }
};

TEST(ColourSnap, MovesAnOutlineOntoTheColourEdgeWithinTheBand) {
  SnapScene s;
  ColourSnapOptions o;
  o.band_px = 3;
  o.radius_px = 8;
  SnapToColour(s.bgr, o, &s.labels);
  long long wrong = 0;
  for (int r = 0; r < 60; ++r)
    for (int c = 0; c < 80; ++c) {
      const bool bar = c >= 30 && c < 44 && r >= 5 && r < 55;
      wrong += (s.labels.instance.at<uint16_t>(r, c) == 1) != bar;
    }
  EXPECT_LE(wrong, 10);  // of 750 bar pixels; before, 250 were wrong
  ASSERT_EQ(s.labels.boxes.size(), 1u);
  const BoxLabel& b = s.labels.boxes[0];
  EXPECT_EQ(b.visible_pixels, cv::countNonZero(s.labels.instance == 1));
  EXPECT_NEAR(b.visible_box.x_min, 30, 1);
  EXPECT_NEAR(b.visible_box.x_max, 44, 1);
  EXPECT_GE(b.amodal_pixels, b.visible_pixels);
  EXPECT_LE(b.visible_fraction, 1.0);
  // The amodal box (here the drawn mask's, 27..42) grew to hold the visible one.
  EXPECT_LE(b.amodal_box.x_min, b.visible_box.x_min);
  EXPECT_GE(b.amodal_box.x_max, b.visible_box.x_max);
}

TEST(ColourSnap, OffChangesNothingAndNeighboursTradeByTheColourToo) {
  SnapScene s;
  // A second, green object right of the bar (columns 44-51), touching it: the geometry drew the
  // bar's two right columns (42, 43) as object 2's.
  s.bgr(cv::Rect(44, 5, 8, 50)).setTo(cv::Scalar(40, 160, 40));
  s.labels.instance(cv::Rect(42, 5, 10, 50)).setTo(2);
  BoxLabel neighbour = s.labels.boxes[0];
  neighbour.instance = 1;
  neighbour.visible_box = {42, 5, 52, 55};
  neighbour.visible_pixels = 500;
  neighbour.amodal_pixels = 500;
  neighbour.amodal_box = neighbour.visible_box;
  s.labels.boxes.push_back(neighbour);
  const cv::Mat before = s.labels.instance.clone();
  ColourSnapOptions off;
  off.band_px = 0;
  SnapToColour(s.bgr, off, &s.labels);
  EXPECT_EQ(cv::countNonZero(s.labels.instance != before), 0);
  ColourSnapOptions on;
  on.band_px = 3;
  on.radius_px = 8;
  SnapToColour(s.bgr, on, &s.labels);
  // Object 2's pixels on the bar's colour go to object 1; object 2 keeps its green.
  int wrong = 0;
  for (int r = 5; r < 55; ++r)
    for (int c = 40; c < 48; ++c) wrong += s.labels.instance.at<uint16_t>(r, c) != (c < 44 ? 1 : 2);
  EXPECT_LE(wrong, 10);
  EXPECT_EQ(s.labels.instance.at<uint16_t>(30, 29), 0);  // object 1's too-wide left side went
  ASSERT_EQ(s.labels.boxes.size(), 2u);
  const BoxLabel& b = s.labels.boxes[1];  // object 2, recounted
  EXPECT_EQ(b.visible_pixels, cv::countNonZero(s.labels.instance == 2));
  EXPECT_NEAR(b.visible_box.x_min, 44, 1);
  EXPECT_EQ(b.visible_box.x_max, 52);
  EXPECT_EQ(b.amodal_pixels, 500);  // what the mesh drew, hidden or not, is unchanged
  on.band_px = -1;
  EXPECT_THROW(on.Validate(), OptionError);
}

// A box's visible pixels and bounds, as the labeler gives them, from the mask of value id.
BoxLabel VisibleBox(const cv::Mat& instance, int index) {
  BoxLabel box;
  box.instance = index;
  const cv::Mat mask = instance == index + 1;
  const cv::Rect r = cv::boundingRect(mask);
  box.visible_pixels = cv::countNonZero(mask);
  box.amodal_pixels = box.visible_pixels;
  box.visible_box = {r.x, r.y, r.x + r.width, r.y + r.height};
  box.amodal_box = box.visible_box;
  box.visible_fraction = 1.0;
  return box;
}

TEST(DropSpecks, ASpeckGoesToWhatSurroundsItAndTheBoxesFollow) {
  FrameLabels labels;
  labels.instance = cv::Mat(100, 120, CV_16UC1, cv::Scalar(0));
  labels.instance(cv::Rect(10, 10, 40, 40)).setTo(1);  // object 1: 1600 pixels
  labels.instance(cv::Rect(60, 60, 20, 20)).setTo(1);  // and a second piece of 400: kept
  labels.instance(cv::Rect(100, 5, 3, 3)).setTo(1);    // a speck on the background
  labels.instance(cv::Rect(60, 10, 30, 30)).setTo(2);  // object 2
  labels.instance(cv::Rect(70, 20, 2, 2)).setTo(1);    // a speck of object 1 inside object 2
  labels.boxes = {VisibleBox(labels.instance, 0), VisibleBox(labels.instance, 1)};
  ASSERT_EQ(labels.boxes[0].visible_box.x_max, 103);  // the speck stretched the box
  EXPECT_EQ(DropSpecks(IslandOptions(), &labels), 9 + 4);
  EXPECT_EQ(labels.instance.at<uint16_t>(6, 101), 0);
  EXPECT_EQ(labels.instance.at<uint16_t>(21, 71), 2);
  const BoxLabel& one = labels.boxes[0];
  EXPECT_EQ(one.visible_pixels, 1600 + 400);
  EXPECT_EQ(one.visible_box.x_min, 10);
  EXPECT_EQ(one.visible_box.y_min, 10);
  EXPECT_EQ(one.visible_box.x_max, 80);
  EXPECT_EQ(one.visible_box.y_max, 80);
  EXPECT_EQ(labels.boxes[1].visible_pixels, 900);
  // A share of the object: the second piece (400 of 2000 pixels) is under a quarter of it.
  IslandOptions share;
  share.min_fraction = 0.25;
  EXPECT_EQ(DropSpecks(share, &labels), 400);
  EXPECT_EQ(labels.boxes[0].visible_pixels, 1600);
  EXPECT_EQ(labels.boxes[0].visible_box.x_max, 50);
  labels.instance(cv::Rect(60, 60, 20, 20)).setTo(1);
  // Off: every piece stays.
  labels.instance(cv::Rect(100, 5, 3, 3)).setTo(1);
  labels.boxes[0] = VisibleBox(labels.instance, 0);
  IslandOptions off;
  off.min_pixels = 0;
  EXPECT_EQ(DropSpecks(off, &labels), 0);
  EXPECT_EQ(labels.instance.at<uint16_t>(6, 101), 1);
  off.min_fraction = 2;
  EXPECT_THROW(off.Validate(), OptionError);
}

}  // namespace
}  // namespace scenelabel

// The studio's logic without a window: document undo/redo and saving, the view camera's rays,
// picking, box placement and one-click fitting on a synthetic scene, and the tools.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <opencv2/core.hpp>

#include "scenelabel/io/annotations.h"
#include "scenelabel/io/json_util.h"
#include "scenelabel/io/scene_layout.h"
#include "scenelabel/recon/tsdf_volume.h"
#include "scenelabel/render/ray_caster.h"
#include "scenelabel/studio/box_tools.h"
#include "scenelabel/studio/controller.h"
#include "scenelabel/studio/document.h"
#include "scenelabel/studio/scene_fit.h"
#include "scenelabel/studio/studio_input.h"
#include "scenelabel/studio/view_camera.h"
#include "scenelabel/synth/synth_scene.h"
#include "scenelabel/util/error.h"
#include "scenelabel/util/fs.h"
#include "scenelabel/util/text.h"
#include "testing/meshes.h"

namespace scenelabel {
namespace {
namespace fs = std::filesystem;

struct TempScene {
  fs::path dir;
  TempScene() {
    dir = fs::temp_directory_path() / ("scenelabel-studio-" + std::to_string(::getpid()) + "-" +
                                       std::to_string(reinterpret_cast<uintptr_t>(this)));
    fs::remove_all(dir);
    CreateDirectories(dir / "scene");
    DatasetMetadata m;
    ClassInfo c;
    c.class_id = 0;
    c.name = "box";
    c.size = {0.3, 0.2, 0.25};
    m.classes.push_back(c);
    c.class_id = 1;
    c.name = "pole";
    m.classes.push_back(c);
    WriteMetadata(dir / "metadata.json", m);
  }
  ~TempScene() { fs::remove_all(dir); }
};

// The synth world (floor at y = 0, objects on it) fused like a real scan: exact depth from 36
// views around it into a 1 cm TSDF, meshed; computed once. And its true boxes.
Mesh WorldMesh(std::vector<OrientedBox>* boxes) {
  static Mesh fused;
  static std::vector<OrientedBox> truth;
  if (fused.triangles.empty()) {
    SynthWorldOptions o;
    o.seed = 3;
    const SynthWorld world = BuildSynthWorld(o);
    RayCaster caster;
    for (const SynthSurface& s : world.surfaces) caster.AddMesh(s.mesh);
    caster.Commit();
    PinholeCamera cam;
    cam.width = 200;
    cam.height = 150;
    cam.fx = cam.fy = 150;
    cam.cx = 99.5;
    cam.cy = 74.5;
    TsdfOptions t;
    t.voxel_size = 0.01;
    TsdfVolume volume(t);
    for (int i = 0; i < 36; ++i) {
      const double a = 2 * M_PI * i / 36, r = 1.6, h = (i % 2) ? 1.3 : 0.7;
      const Eigen::Vector3d eye(r * std::cos(a), h, r * std::sin(a));
      // OpenCV camera axes: z towards the scene centre, y down.
      const Eigen::Vector3d z = (Eigen::Vector3d(0, 0.2, 0) - eye).normalized();
      const Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitY()).normalized() * -1.0;
      const Eigen::Vector3d y = z.cross(x);
      Eigen::Matrix3d R;
      R.col(0) = x;
      R.col(1) = y;
      R.col(2) = z;
      const Rigid3d pose(Eigen::Quaterniond(R), eye);
      HitImage hits;
      caster.Render(cam, pose, &hits);
      cv::Mat depth(cam.height, cam.width, CV_32FC1);
      for (int row = 0; row < cam.height; ++row)
        for (int col = 0; col < cam.width; ++col)
          depth.at<float>(row, col) = hits.depth[hits.Index(row, col)];
      volume.Integrate(depth, cam, cv::Mat(), PinholeCamera(), pose);
    }
    fused = volume.ExtractMesh(2.0f);
    for (const SynthObject& obj : world.objects) truth.push_back(obj.true_box);
  }
  *boxes = truth;
  return fused;
}

InputOutcome PressKey(StudioInput* input, Key key, KeyMods mods = {}) {
  InputEvent e;
  e.key = key;
  e.mods = mods;
  return input->Handle(e);
}

// A point of the fused floor away from the objects, and a downward ray onto it.
ViewRay FloorRay(const ScenePicker& picker) {
  for (int i = 0; i < 64; ++i) {
    const double a = 2 * M_PI * i / 64;
    ViewRay ray;
    ray.origin = {1.0 * std::cos(a), 2.0, 1.0 * std::sin(a)};
    ray.direction = {0, -1, 0};
    const auto hit = picker.Pick(ray);
    if (hit && std::abs(hit->point.y()) < 0.01 && hit->normal.y() > 0.95) return ray;
  }
  ADD_FAILURE() << "no floor found";
  return {};
}

TEST(Document, EditsUndoRedoAndDirtyState) {
  TempScene scene;
  AnnotationDocument doc(scene.dir);
  EXPECT_FALSE(doc.dirty());
  EXPECT_EQ(doc.ClassName(1), "pole");
  EXPECT_EQ(doc.ClassSize(0), Eigen::Vector3d(0.3, 0.2, 0.25));
  Annotations a;
  BoxAnnotation b;
  b.box.dimensions = {1, 1, 1};
  a.boxes.push_back(b);
  doc.Edit("add box", a, {ItemKind::kBox, 0});
  EXPECT_TRUE(doc.dirty());
  EXPECT_EQ(doc.UndoName(), "add box");
  doc.Undo();
  EXPECT_TRUE(doc.annotations().boxes.empty());
  EXPECT_FALSE(doc.dirty());  // back to the saved state
  EXPECT_EQ(doc.selection().kind, ItemKind::kNone);
  doc.Redo();
  EXPECT_EQ(doc.annotations().boxes.size(), 1u);
  EXPECT_EQ(doc.selection().kind, ItemKind::kBox);
  EXPECT_TRUE(doc.dirty());
  // Save: atomic, then a second save keeps the first as .bak; a new edit clears redo.
  doc.Save();
  EXPECT_FALSE(doc.dirty());
  ASSERT_TRUE(fs::exists(scene.dir / "annotations.json"));
  a.boxes.push_back(b);
  doc.Edit("add box", a, {ItemKind::kBox, 1});
  EXPECT_FALSE(doc.CanRedo());
  doc.Save();
  EXPECT_EQ(ReadAnnotations(scene.dir / "annotations.json.bak").boxes.size(), 1u);
  EXPECT_EQ(ReadAnnotations(scene.dir / "annotations.json").boxes.size(), 2u);
  // Reopening reads what was saved.
  AnnotationDocument again(scene.dir);
  EXPECT_EQ(again.annotations().boxes.size(), 2u);
}

TEST(Document, AutosaveAndRestore) {
  TempScene scene;
  {
    AnnotationDocument doc(scene.dir);
    Annotations a;
    KeypointAnnotation k;
    k.position = {1, 2, 3};
    a.keypoints.push_back(k);
    doc.Edit("add keypoint", a, {});
    EXPECT_TRUE(doc.MaybeAutosave(100.0, 30.0));
    EXPECT_FALSE(doc.MaybeAutosave(110.0, 30.0));  // nothing new, and too soon
    ASSERT_TRUE(fs::exists(doc.AutosavePath()));
    // The "crash": the document goes away unsaved.
  }
  AnnotationDocument doc(scene.dir);
  EXPECT_TRUE(doc.annotations().keypoints.empty());
  ASSERT_TRUE(doc.HasNewerAutosave());
  doc.RestoreAutosave();
  ASSERT_EQ(doc.annotations().keypoints.size(), 1u);
  EXPECT_TRUE(doc.dirty());
  doc.Save();
  EXPECT_FALSE(fs::exists(doc.AutosavePath()));
  EXPECT_FALSE(doc.HasNewerAutosave());
}

// The studio opens (and F returns) looking from the side the capture's cameras were on, from
// about their height: the side of the objects the mesh has.
TEST(ViewCamera, FitToSceneLooksFromTheCameras) {
  Eigen::AlignedBox3d bounds(Eigen::Vector3d(-1, 0, -1), Eigen::Vector3d(1, 1, 1));
  for (const Eigen::Vector3d& up : {Eigen::Vector3d(0, 1, 0), Eigen::Vector3d(0, -1, 0)}) {
    std::vector<Rigid3d> cameras;
    for (double z : {-0.5, 0.0, 0.5})
      cameras.emplace_back(Eigen::Quaterniond::Identity(),
                           Eigen::Vector3d(3, 0.5 + 2.5 * up.y(), z));
    ViewCamera camera;
    camera.SetUp(up);
    camera.FitToScene(bounds, cameras);
    const Eigen::Vector3d offset = camera.Eye() - camera.target;
    EXPECT_GT(offset.x(), 0.9 * offset.norm() * std::cos(camera.pitch)) << up.transpose();
    EXPECT_NEAR(std::abs(offset.z()), 0.0, 1e-9);
    EXPECT_NEAR(camera.pitch, std::atan2(2.5, 3.0), 1e-9);  // as high as the cameras
    // Without cameras: FitTo alone, the yaw as it was.
    ViewCamera plain;
    plain.SetUp(up);
    const double yaw = plain.yaw;
    plain.FitToScene(bounds, {});
    EXPECT_EQ(plain.yaw, yaw);
    EXPECT_NEAR((plain.target - bounds.center()).norm(), 0.0, 1e-12);
  }
}

TEST(ViewCamera, PixelRayHitsWhatItProjectsTo) {
  ViewCamera cam;
  cam.width = 800;
  cam.height = 600;
  cam.target = {0.5, 0.2, -0.3};
  for (bool ortho : {false, true}) {
    cam.orthographic = ortho;
    const Eigen::Vector3d p(0.7, 0.4, -0.1);
    Eigen::Vector2d px;
    ASSERT_TRUE(cam.ProjectToWindow(p, &px));
    const ViewRay ray = cam.PixelRay(px.x(), px.y());
    const Eigen::Vector3d d = p - ray.origin;
    EXPECT_LT((d - d.dot(ray.direction) * ray.direction).norm(), 1e-4) << ortho;
  }
  // The window centre looks at the target; orbit keeps the distance; fit frames a box.
  cam.orthographic = false;
  const ViewRay centre = cam.PixelRay(400, 300);
  EXPECT_LT((centre.direction - cam.Forward()).norm(), 1e-9);
  cam.Orbit(100, 30);
  EXPECT_NEAR((cam.Eye() - cam.target).norm(), cam.distance, 1e-9);
  cam.FitTo(Eigen::AlignedBox3d(Eigen::Vector3d(-1, 0, -1), Eigen::Vector3d(1, 2, 1)));
  EXPECT_LT((cam.target - Eigen::Vector3d(0, 1, 0)).norm(), 1e-12);
  cam.SetStandardView(StandardView::kTop);
  EXPECT_TRUE(cam.orthographic);
  EXPECT_LT(cam.Forward().dot(Eigen::Vector3d::UnitY()), -0.999);
}

TEST(BoxTools, PlacedBoxStandsOnTheClickedSurface) {
  std::vector<OrientedBox> truth;
  ScenePicker picker(WorldMesh(&truth));
  // Straight down onto the floor away from the objects.
  const auto hit = picker.Pick(FloorRay(picker));
  ASSERT_TRUE(hit);
  EXPECT_NEAR(hit->point.y(), 0.0, 0.005);
  EXPECT_GT(hit->normal.y(), 0.95);
  const OrientedBox box = PlaceBoxOnSurface(*hit, Eigen::Vector3d::UnitY(), true, {0.3, 0.2, 0.25},
                                            Eigen::Vector3d(0, -0.7, -0.7).normalized());
  EXPECT_NEAR(box.center.y(), hit->point.y() + 0.1, 1e-9);  // bottom on the floor
  EXPECT_LT((box.rotation * Eigen::Vector3d::UnitY() - Eigen::Vector3d::UnitY()).norm(), 1e-9);
  EXPECT_GT((box.rotation * Eigen::Vector3d::UnitZ()).z(), 0.99);  // faces the viewer (+z)
  EXPECT_NEAR(box.rotation.toRotationMatrix().determinant(), 1.0, 1e-9);
}

TEST(BoxTools, OneClickFitMatchesTheTrueBoxes) {
  std::vector<OrientedBox> truth;
  ScenePicker picker(WorldMesh(&truth));
  for (size_t k = 0; k < truth.size(); ++k) {
    // A click from above and to the side at the object's top centre.
    const OrientedBox& t = truth[k];
    const Eigen::Vector3d aim = t.center + Eigen::Vector3d(0, 0.3 * t.dimensions.y(), 0);
    ViewRay ray;
    ray.origin = aim + Eigen::Vector3d(1.2, 1.0, 0.8);
    ray.direction = (aim - ray.origin).normalized();
    const auto hit = picker.Pick(ray);
    ASSERT_TRUE(hit) << k;
    const auto fit = FitBoxAtHit(picker, *hit, Eigen::Vector3d::UnitY());
    ASSERT_TRUE(fit) << k;
    EXPECT_TRUE(fit->found_support);
    EXPECT_NEAR(fit->support_height, 0.0, 0.005);
    const double iou = BoxIou3d(fit->box, t);
    std::printf("object %zu: fitted 3D IoU %.3f\n", k, iou);
    // Objects 0..4: a box, a bottle, a pole on a round base, a pouf and a stool on thin legs.
    EXPECT_GT(iou, 0.7) << "object " << k;
  }
  // Clicking the floor itself fits nothing.
  EXPECT_FALSE(FitBoxAtHit(picker, *picker.Pick(FloorRay(picker)), Eigen::Vector3d::UnitY()));
}

TEST(BoxTools, IouAndRayBox) {
  OrientedBox a;
  a.dimensions = {1, 1, 1};
  OrientedBox b = a;
  b.center = {0.5, 0, 0};
  EXPECT_NEAR(BoxIou3d(a, a), 1.0, 1e-9);
  EXPECT_NEAR(BoxIou3d(a, b), 0.5 / 1.5, 0.02);
  ViewRay ray;
  ray.origin = {-3, 0, 0};
  ray.direction = {1, 0, 0};
  EXPECT_NEAR(*RayBoxDistance(ray, a), 2.5, 1e-12);
  ray.origin = {-3, 2, 0};
  EXPECT_FALSE(RayBoxDistance(ray, a));
}

// The controller's tests: WorldMesh's objects picked through, an empty document in a temporary
// scene, a controller with +y up.
class Controller : public ::testing::Test {
 protected:
  TempScene scene;
  std::vector<OrientedBox> truth;
  ScenePicker picker{WorldMesh(&truth)};
  AnnotationDocument doc{scene.dir};
  StudioController c{&doc, &picker, Eigen::Vector3d::UnitY(), true};
};

TEST_F(Controller, ToolsMakeUndoableEdits) {
  auto ray_to = [](const Eigen::Vector3d& p) {
    ViewRay r;
    r.origin = p + Eigen::Vector3d(0.8, 1.2, 0.6);
    r.direction = (p - r.origin).normalized();
    return r;
  };
  // B: a click on the floor places a box of the current class's size standing there.
  c.SetTool(Tool::kBox);
  const Eigen::Vector3d floor = picker.Pick(FloorRay(picker))->point;
  c.Click(ray_to(floor), false);
  ASSERT_EQ(doc.annotations().boxes.size(), 1u);
  EXPECT_NEAR(doc.annotations().boxes[0].box.center.y(), 0.1, 0.01);
  // Shift+click on an object fits a tight box.
  const OrientedBox& t = truth[0];
  c.Click(ray_to(t.center + Eigen::Vector3d(0, 0.3 * t.dimensions.y(), 0)), true);
  ASSERT_EQ(doc.annotations().boxes.size(), 2u);
  EXPECT_GT(BoxIou3d(doc.annotations().boxes[1].box, t), 0.7);
  // Class, duplicate, delete, undo.
  EXPECT_EQ(doc.selection(), (Selection{ItemKind::kBox, 1}));
  c.SetClassOfSelected(1);
  EXPECT_EQ(doc.annotations().boxes[1].class_id, 1);
  c.DuplicateSelected();
  EXPECT_EQ(doc.annotations().boxes.size(), 3u);
  c.DeleteSelected();
  EXPECT_EQ(doc.annotations().boxes.size(), 2u);
  doc.Undo();
  EXPECT_EQ(doc.annotations().boxes.size(), 3u);
  // V: clicking a box selects it.
  c.SetTool(Tool::kSelect);
  c.Click(ray_to(doc.annotations().boxes[0].box.center), false);
  EXPECT_EQ(doc.selection(), (Selection{ItemKind::kBox, 0}));
  // K and R.
  c.SetTool(Tool::kKeypoint);
  c.Click(ray_to(floor), false);
  EXPECT_EQ(doc.annotations().keypoints.size(), 1u);
  c.SetTool(Tool::kRectangle);
  const Eigen::Vector3d along = Eigen::Vector3d(-floor.z(), 0, floor.x()).normalized();
  const Eigen::Vector3d inward = -Eigen::Vector3d(floor.x(), 0, floor.z()).normalized();
  c.Click(ray_to(floor), false);
  c.Click(ray_to(floor + 0.4 * along), false);
  EXPECT_EQ(c.pending_rectangle_points(), 2);
  c.Click(ray_to(floor + 0.2 * along + 0.3 * inward), false);
  ASSERT_EQ(doc.annotations().rectangles.size(), 1u);
  const RectangleAnnotation& r = doc.annotations().rectangles[0];
  EXPECT_NEAR(r.size.x(), 0.4, 0.02);
  EXPECT_NEAR(r.size.y(), 0.3, 0.02);
  EXPECT_GT(std::abs((r.rotation * Eigen::Vector3d::UnitZ()).y()), 0.99);  // on the floor
}

// In clutter boxes overlap: a click with the select tool picks the smallest box around the
// surface point under the cursor, not the box the ray meets first.
TEST_F(Controller, SelectPicksTheBoxAroundTheClickedSurface) {
  Annotations a;
  BoxAnnotation big;
  big.box.center = truth[0].center;
  big.box.dimensions = truth[0].dimensions * 4;  // around the object and beyond
  BoxAnnotation small;
  small.box = truth[0];
  small.box.dimensions *= 1.1;
  a.boxes = {big, small};
  doc.Edit("boxes", a, Selection());
  c.SetTool(Tool::kSelect);
  ViewRay ray;  // from above, onto the object's top
  ray.origin = truth[0].center + Eigen::Vector3d(0, 3, 0);
  ray.direction = -Eigen::Vector3d::UnitY();
  ASSERT_TRUE(picker.Pick(ray));
  c.Click(ray, false);
  EXPECT_EQ(doc.selection(), (Selection{ItemKind::kBox, 1}));
  // Off the object (the floor beside it, inside the big box only): the big box.
  ray.origin += truth[0].rotation * Eigen::Vector3d(1.5 * truth[0].dimensions.x(), 0, 0);
  c.Click(ray, false);
  EXPECT_EQ(doc.selection(), (Selection{ItemKind::kBox, 0}));
  // Where the ray meets no surface in any box, the nearest box it meets.
  ray.origin = truth[0].center + Eigen::Vector3d(0, 0.5 * truth[0].dimensions.y(), 10);
  ray.direction = -Eigen::Vector3d::UnitZ();
  ray.origin.y() = truth[0].center.y() + 1.9 * truth[0].dimensions.y();  // over the object
  c.Click(ray, false);
  EXPECT_EQ(doc.selection(), (Selection{ItemKind::kBox, 0}));
}

TEST_F(Controller, DragMovesTurnsAndResizesTheSelectedBox) {
  Annotations a;
  BoxAnnotation b;
  b.box.center = {0, 0.1, 0};
  b.box.dimensions = {0.4, 0.2, 0.4};
  a.boxes.push_back(b);
  doc.Edit("add box", a, {ItemKind::kBox, 0});
  auto ray_at = [](const Eigen::Vector3d& p) {
    ViewRay r;
    r.origin = p + Eigen::Vector3d(0, 2, 1);
    r.direction = (p - r.origin).normalized();
    return r;
  };
  // Move: grab the top face centre, drag 0.3 m along +x.
  ASSERT_TRUE(c.BeginDrag(ray_at({0, 0.2, 0}), StudioController::DragMode::kMove));
  c.UpdateDrag(ray_at({0.3, 0.2, 0}));
  EXPECT_LT((c.dragged_box().center - Eigen::Vector3d(0.3, 0.1, 0)).norm(), 1e-6);
  EXPECT_LT((doc.annotations().boxes[0].box.center - Eigen::Vector3d(0, 0.1, 0)).norm(),
            1e-12);  // preview only
  c.EndDrag();
  EXPECT_LT((doc.annotations().boxes[0].box.center - Eigen::Vector3d(0.3, 0.1, 0)).norm(), 1e-6);
  EXPECT_EQ(doc.UndoName(), "move box");
  // Rotate: grab a top corner region and swing it a quarter turn about the centre.
  const Eigen::Vector3d centre(0.3, 0.2, 0);
  ASSERT_TRUE(c.BeginDrag(ray_at(centre + Eigen::Vector3d(0.15, 0, 0)),
                          StudioController::DragMode::kRotate));
  c.UpdateDrag(ray_at(centre + Eigen::Vector3d(0, 0, -0.15)));
  c.EndDrag();
  const Eigen::Vector3d x_axis = doc.annotations().boxes[0].box.rotation * Eigen::Vector3d::UnitX();
  EXPECT_LT((x_axis - Eigen::Vector3d(0, 0, -1)).norm(), 1e-6);
  // Resize: grab the side face facing the camera (+z) and pull it 0.1 m out.
  doc.Undo();
  const double half = 0.2;
  ASSERT_TRUE(
      c.BeginDrag(ray_at(Eigen::Vector3d(0.3, 0.1, half)), StudioController::DragMode::kResize));
  c.UpdateDrag(ray_at(Eigen::Vector3d(0.3, 0.1, half + 0.1)));
  c.EndDrag();
  const OrientedBox& r = doc.annotations().boxes[0].box;
  EXPECT_NEAR(r.dimensions.z(), 0.5, 0.02);
  EXPECT_NEAR(r.center.z() - r.dimensions.z() / 2, -0.2, 1e-6);  // the far face stayed
  // Missing the box starts no drag.
  EXPECT_FALSE(c.BeginDrag(ray_at({2, 0, 2}), StudioController::DragMode::kMove));
}

// The window only translates GLFW events; this is every key and gesture of the README's table.
TEST(StudioInput, KeysAndGesturesDoWhatTheReadmeSays) {
  TempScene scene;
  std::vector<OrientedBox> truth;
  const Mesh mesh = WorldMesh(&truth);
  ScenePicker picker(mesh);
  AnnotationDocument doc(scene.dir);
  StudioController c(&doc, &picker, Eigen::Vector3d::UnitY(), true);
  ViewCamera camera;
  camera.width = 640;
  camera.height = 400;
  Eigen::AlignedBox3d bounds;
  for (const Eigen::Vector3f& v : mesh.vertices) bounds.extend(v.cast<double>());
  camera.FitTo(bounds);
  ViewToggles toggles;
  StudioInput input(&camera, &c, &doc, &toggles);
  auto key = [&](Key k, KeyMods mods = {}) { return PressKey(&input, k, mods); };
  auto mouse = [&](InputEvent::Type type, const Eigen::Vector2d& at, KeyMods mods = {},
                   MouseButton button = MouseButton::kLeft) {
    InputEvent e;
    e.type = type;
    e.button = button;
    e.mods = mods;
    e.x = at.x();
    e.y = at.y();
    return input.Handle(e);
  };
  auto click = [&](const Eigen::Vector2d& at, KeyMods mods = {}) {
    mouse(InputEvent::Type::kMove, at);
    mouse(InputEvent::Type::kButtonPress, at, mods);
    return mouse(InputEvent::Type::kButtonRelease, at, mods);
  };
  Eigen::Vector2d object;
  ASSERT_TRUE(camera.ProjectToWindow(
      truth[0].center + Eigen::Vector3d(0, 0.3 * truth[0].dimensions.y(), 0), &object));
  // Tools.
  key(Key::kK);
  EXPECT_EQ(c.tool(), Tool::kKeypoint);
  key(Key::kR);
  EXPECT_EQ(c.tool(), Tool::kRectangle);
  key(Key::kV);
  EXPECT_EQ(c.tool(), Tool::kSelect);
  key(Key::kB);
  EXPECT_EQ(c.tool(), Tool::kBox);
  // Shift+click fits a box; a digit sets its class; Ctrl+D duplicates, Del deletes.
  const InputOutcome fitted = click(object, {false, true, false});
  ASSERT_EQ(doc.annotations().boxes.size(), 1u) << fitted.status;
  EXPECT_FALSE(fitted.status.empty());
  double best_iou = 0;  // the object under the cursor (the view may show another in front)
  for (const OrientedBox& t : truth)
    best_iou = std::max(best_iou, BoxIou3d(doc.annotations().boxes[0].box, t));
  EXPECT_GT(best_iou, 0.5);
  key(Key::k1);
  EXPECT_EQ(doc.annotations().boxes[0].class_id, 1);
  key(Key::k7);  // not a class of metadata.json: nothing
  EXPECT_EQ(doc.annotations().boxes[0].class_id, 1);
  const long long one_box = doc.generation();
  key(Key::kD, {true, false, false});
  EXPECT_EQ(doc.annotations().boxes.size(), 2u);
  EXPECT_NE(doc.generation(), one_box);  // what the frame preview compares
  doc.Undo();
  EXPECT_EQ(doc.generation(), one_box);
  doc.Redo();
  key(Key::kDelete);
  EXPECT_EQ(doc.annotations().boxes.size(), 1u);
  doc.Select({ItemKind::kBox, 0});
  key(Key::kBackspace);
  EXPECT_EQ(doc.annotations().boxes.size(), 0u);
  // Ctrl+Z, Ctrl+Y, Ctrl+Shift+Z.
  key(Key::kZ, {true, false, false});
  EXPECT_EQ(doc.annotations().boxes.size(), 1u);
  key(Key::kY, {true, false, false});
  EXPECT_EQ(doc.annotations().boxes.size(), 0u);
  key(Key::kZ, {true, false, false});
  key(Key::kZ, {true, false, false});
  EXPECT_EQ(doc.annotations().boxes.size(), 2u);
  key(Key::kZ, {true, true, false});  // redo the delete
  EXPECT_EQ(doc.annotations().boxes.size(), 1u);
  // What the window does itself: save, quit, fit the view.
  EXPECT_TRUE(key(Key::kS, {true, false, false}).save);
  EXPECT_TRUE(key(Key::kQ, {true, false, false}).request_quit);
  key(Key::kEscape);  // nothing selected: F fits the scene
  EXPECT_TRUE(key(Key::kF).fit_view);
  // F with a box selected frames that box.
  doc.Select({ItemKind::kBox, 0});
  const ViewCamera before_frame = camera;
  EXPECT_FALSE(key(Key::kF).fit_view);
  EXPECT_LT((camera.target - doc.annotations().boxes[0].box.center).norm(), 1e-9);
  EXPECT_LT(camera.distance, before_frame.distance);
  key(Key::kEscape);
  camera = before_frame;
  // View toggles and standard views.
  key(Key::kT);
  EXPECT_FALSE(toggles.show_frusta);
  key(Key::kP);
  EXPECT_TRUE(toggles.show_preview);
  key(Key::k2, {false, true, false});
  EXPECT_TRUE(toggles.show_points);
  key(Key::k1, {false, true, false});
  EXPECT_FALSE(toggles.show_points);
  key(Key::kF1);
  EXPECT_TRUE(camera.orthographic);
  key(Key::kF4);
  EXPECT_FALSE(camera.orthographic);
  // A key the GUI wants goes to the GUI.
  InputEvent typed;
  typed.key = Key::kV;
  typed.gui_wants = true;
  input.Handle(typed);
  EXPECT_EQ(c.tool(), Tool::kBox);
  // Left drag orbits, Shift+left drag and middle drag pan, the wheel zooms; none is a click.
  const size_t boxes = doc.annotations().boxes.size();
  const Eigen::Vector2d start(320, 200), end(380, 230);
  const double yaw = camera.yaw;
  mouse(InputEvent::Type::kMove, start);
  mouse(InputEvent::Type::kButtonPress, start);
  mouse(InputEvent::Type::kMove, end);
  mouse(InputEvent::Type::kButtonRelease, end);
  EXPECT_NE(camera.yaw, yaw);
  EXPECT_EQ(doc.annotations().boxes.size(), boxes);
  const Eigen::Vector3d target = camera.target;
  mouse(InputEvent::Type::kButtonPress, end, {}, MouseButton::kMiddle);
  mouse(InputEvent::Type::kMove, start);
  mouse(InputEvent::Type::kButtonRelease, start, {}, MouseButton::kMiddle);
  EXPECT_GT((camera.target - target).norm(), 1e-6);
  const double distance = camera.distance;
  InputEvent wheel;
  wheel.type = InputEvent::Type::kScroll;
  wheel.y = 1;
  input.Handle(wheel);
  EXPECT_LT(camera.distance, distance);
  // Select tool: press on the selected box and drag moves it as one undoable edit.
  camera.FitTo(bounds);
  key(Key::kV);
  doc.Select({ItemKind::kBox, 0});
  const OrientedBox before = doc.annotations().boxes[0].box;
  Eigen::Vector2d grab;
  ASSERT_TRUE(camera.ProjectToWindow(
      before.center + Eigen::Vector3d(0, before.dimensions.y() / 2, 0), &grab));
  mouse(InputEvent::Type::kMove, grab);
  mouse(InputEvent::Type::kButtonPress, grab);
  EXPECT_TRUE(c.dragging());
  mouse(InputEvent::Type::kMove, grab + Eigen::Vector2d(40, 0));
  mouse(InputEvent::Type::kButtonRelease, grab + Eigen::Vector2d(40, 0));
  EXPECT_FALSE(c.dragging());
  EXPECT_GT((doc.annotations().boxes[0].box.center - before.center).norm(), 0.01);
  EXPECT_EQ(doc.UndoName(), "move box");
}

TEST(StudioInput, ProposalsAreCycledAcceptedAndRejectedByKeysAndUndone) {
  TempScene scene;
  Annotations start;
  for (int i = 0; i < 3; ++i) {
    ProposalAnnotation p;
    p.box.class_id = 0;
    p.box.box.center = Eigen::Vector3d(i, 0.1, 0);
    p.box.box.dimensions = Eigen::Vector3d(0.3, 0.2, 0.25);
    p.score = 0.9 - 0.3 * i;  // 0.9, 0.6, 0.3
    start.proposals.push_back(p);
  }
  WriteAnnotations(scene.dir / "annotations.json", start);
  std::vector<OrientedBox> truth;
  ScenePicker picker(WorldMesh(&truth));
  AnnotationDocument doc(scene.dir);
  StudioController c(&doc, &picker, Eigen::Vector3d::UnitY(), true);
  ViewCamera camera;
  ViewToggles toggles;
  StudioInput input(&camera, &c, &doc, &toggles);
  auto key = [&](Key k, KeyMods mods = {}) { return PressKey(&input, k, mods); };
  KeyMods shift;
  shift.shift = true;
  // Tab walks the proposals and turns the view to each; Shift+Tab walks back, wrapping.
  key(Key::kTab);
  EXPECT_EQ(doc.selection(), (Selection{ItemKind::kProposal, 0}));
  key(Key::kTab);
  EXPECT_EQ(doc.selection(), (Selection{ItemKind::kProposal, 1}));
  EXPECT_NEAR(camera.target.x(), 1.0, 1e-12);
  key(Key::kTab, shift);
  key(Key::kTab, shift);
  EXPECT_EQ(doc.selection(), (Selection{ItemKind::kProposal, 2}));
  // Enter accepts it into the boxes with its class; a digit accepts with that class.
  key(Key::kEnter);
  ASSERT_EQ(doc.annotations().boxes.size(), 1u);
  EXPECT_NEAR(doc.annotations().boxes[0].box.center.x(), 2.0, 1e-12);
  EXPECT_EQ(doc.annotations().proposals.size(), 2u);
  key(Key::kTab);
  key(Key::k1);
  ASSERT_EQ(doc.annotations().boxes.size(), 2u);
  EXPECT_EQ(doc.annotations().boxes[1].class_id, 1);
  // Del rejects; undo brings back each step.
  key(Key::kTab);
  key(Key::kDelete);
  EXPECT_TRUE(doc.annotations().proposals.empty());
  EXPECT_EQ(doc.annotations().boxes.size(), 2u);
  key(Key::kZ, KeyMods{true, false, false});
  EXPECT_EQ(doc.annotations().proposals.size(), 1u);
  key(Key::kZ, KeyMods{true, false, false});
  key(Key::kZ, KeyMods{true, false, false});
  EXPECT_EQ(doc.annotations().proposals.size(), 3u);
  EXPECT_TRUE(doc.annotations().boxes.empty());
  // Accept all above a score: one edit.
  EXPECT_NE(c.AcceptProposalsAbove(0.5).find("2"), std::string::npos);
  EXPECT_EQ(doc.annotations().boxes.size(), 2u);
  EXPECT_EQ(doc.annotations().proposals.size(), 1u);
  doc.Undo();
  EXPECT_EQ(doc.annotations().proposals.size(), 3u);
  // After an accept, Tab goes on with the proposal that followed the accepted one.
  key(Key::kTab);
  key(Key::kEnter);
  EXPECT_NEAR(doc.annotations().boxes[0].box.center.x(), 0.0, 1e-12);
  key(Key::kTab);
  ASSERT_EQ(doc.selection().kind, ItemKind::kProposal);
  EXPECT_NEAR(doc.annotations().proposals[doc.selection().index].box.box.center.x(), 1.0, 1e-12);
  // Shift+Enter: all at or above the panel's score (0.5 by default), the 0.6 one here.
  key(Key::kEnter, shift);
  EXPECT_EQ(doc.annotations().boxes.size(), 2u);
  // Saved, the accepted boxes are labels and the rest stay proposals.
  doc.Save();
  const Annotations saved = ReadAnnotations(scene.dir / "annotations.json");
  EXPECT_EQ(saved.boxes.size(), 2u);
  ASSERT_EQ(saved.proposals.size(), 1u);
  EXPECT_NEAR(saved.proposals[0].score, 0.3, 1e-9);
}

// The class for new items is automatic by default: a Shift+click fit takes the class whose size
// fits (two blocks side by side: the small one alone, or the pair); a digit right after it fits
// the box again with that class's size; Esc selects nothing, and then a digit sets the class for
// new items; A makes it automatic again.
TEST(StudioInput, AutomaticClassFitsTheSizeThatFitsAndADigitRefits) {
  TempScene scene;
  DatasetMetadata m;
  ClassInfo c0;
  c0.class_id = 0;
  c0.name = "block";
  c0.size = {0.2, 0.12, 0.2};
  ClassInfo c1 = c0;
  c1.class_id = 1;
  c1.name = "pair";
  c1.size = {0.5, 0.2, 0.2};
  m.classes = {c0, c1};
  WriteMetadata(scene.dir / "metadata.json", m);
  auto height = [](float x, float z) {
    if (std::abs(z) > 0.1f) return 0.0f;
    return x > 0.0f && x <= 0.2f ? 0.12f : x >= -0.3f && x <= 0.0f ? 0.2f : 0.0f;
  };
  auto colour = [&](float x, float z) {
    return height(x, z) == 0.12f ? Eigen::Vector3f(0.2f, 0.3f, 0.8f)
           : height(x, z) > 0.0f ? Eigen::Vector3f(0.8f, 0.2f, 0.2f)
                                 : Eigen::Vector3f(0.5f, 0.5f, 0.45f);
  };
  ScenePicker picker(testing::HeightField(height, colour, -1.0f, 1.0f, -1.0f, 1.0f, 0.01f));
  AnnotationDocument doc(scene.dir);
  EXPECT_EQ(doc.current_class(), AnnotationDocument::kAutoClass);
  StudioController c(&doc, &picker, Eigen::Vector3d::UnitY(), true);
  ViewCamera camera;
  ViewToggles toggles;
  StudioInput input(&camera, &c, &doc, &toggles);
  auto key = [&](Key k) { return PressKey(&input, k).status; };
  auto widest = [](const OrientedBox& b) { return std::max(b.dimensions.x(), b.dimensions.z()); };
  ViewRay down;
  down.origin = {0.1, 1.0, 0.0};
  down.direction = {0, -1, 0};
  c.Click(down, /*shift=*/true);
  ASSERT_EQ(doc.annotations().boxes.size(), 1u);
  EXPECT_EQ(doc.annotations().boxes[0].class_id, 0);
  EXPECT_NEAR(widest(doc.annotations().boxes[0].box), 0.2, 0.03) << "the small block alone";
  // The digit right after the fit: the pair's size, the pair's box.
  EXPECT_NE(key(Key::k1).find("fitted"), std::string::npos);
  EXPECT_EQ(doc.annotations().boxes[0].class_id, 1);
  EXPECT_NEAR(widest(doc.annotations().boxes[0].box), 0.5, 0.03) << "both blocks";
  EXPECT_EQ(doc.annotations().boxes.size(), 1u);
  // Once edited otherwise (here: class set once), a digit only sets the class.
  const OrientedBox pair = doc.annotations().boxes[0].box;
  key(Key::k0);
  key(Key::k0);
  EXPECT_EQ(doc.annotations().boxes[0].class_id, 0);
  EXPECT_EQ(doc.current_class(), AnnotationDocument::kAutoClass) << "a selection's digit";
  // Esc, then a digit: the class for new items.
  key(Key::kEscape);
  EXPECT_EQ(doc.selection().kind, ItemKind::kNone);
  key(Key::k1);
  EXPECT_EQ(doc.current_class(), 1);
  c.Click(down, /*shift=*/true);
  ASSERT_EQ(doc.annotations().boxes.size(), 2u);
  EXPECT_EQ(doc.annotations().boxes[1].class_id, 1);
  EXPECT_NEAR(widest(doc.annotations().boxes[1].box), widest(pair), 1e-9);
  key(Key::kA);
  EXPECT_EQ(doc.current_class(), AnnotationDocument::kAutoClass);
  // Undo takes back the refit as one edit.
  doc.Undo();
  doc.Undo();
  doc.Undo();
  EXPECT_NEAR(widest(doc.annotations().boxes[0].box), 0.5, 0.03);
  doc.Undo();
  EXPECT_NEAR(widest(doc.annotations().boxes[0].box), 0.2, 0.03);
  EXPECT_EQ(doc.annotations().boxes[0].class_id, 0);
}

// Two blocks side by side, touching, of two colours: Shift+click the small one, PgUp fits both,
// PgDn the small one again; each step is an undoable edit and the walk goes on after undo.
TEST(StudioInput, PageUpAndDownWalkTheSegmentsAtTheFittedClick) {
  TempScene scene;
  auto small_block = [](float x, float z) { return x > 0.0f && x <= 0.2f && std::abs(z) <= 0.1f; };
  auto large_block = [](float x, float z) {
    return x >= -0.3f && x <= 0.0f && std::abs(z) <= 0.1f;
  };
  auto height = [&](float x, float z) {
    return small_block(x, z) ? 0.12f : large_block(x, z) ? 0.2f : 0.0f;
  };
  auto colour = [&](float x, float z) {
    return small_block(x, z)   ? Eigen::Vector3f(0.2f, 0.3f, 0.8f)
           : large_block(x, z) ? Eigen::Vector3f(0.8f, 0.2f, 0.2f)
                               : Eigen::Vector3f(0.5f, 0.5f, 0.45f);
  };
  ScenePicker picker(testing::HeightField(height, colour, -1.0f, 1.0f, -1.0f, 1.0f, 0.01f));
  AnnotationDocument doc(scene.dir);
  doc.SetCurrentClass(1);  // no size: the fit takes the segment as it finds it
  StudioController c(&doc, &picker, Eigen::Vector3d::UnitY(), true);
  ViewCamera camera;
  ViewToggles toggles;
  StudioInput input(&camera, &c, &doc, &toggles);
  auto key = [&](Key k, KeyMods mods = {}) { return PressKey(&input, k, mods).status; };
  EXPECT_NE(key(Key::kPageUp).find("Shift+click"), std::string::npos);  // nothing fitted yet
  ViewRay down;
  down.origin = {0.1, 1.0, 0.0};
  down.direction = {0, -1, 0};
  c.Click(down, /*shift=*/true);
  ASSERT_EQ(doc.annotations().boxes.size(), 1u);
  auto widest = [](const OrientedBox& b) { return std::max(b.dimensions.x(), b.dimensions.z()); };
  const OrientedBox small = doc.annotations().boxes[0].box;
  EXPECT_NEAR(small.dimensions.y(), 0.12, 0.02) << "the small block alone";
  EXPECT_NEAR(widest(small), 0.2, 0.03);
  EXPECT_NE(key(Key::kPageUp).find("larger"), std::string::npos);
  const OrientedBox both = doc.annotations().boxes[0].box;
  EXPECT_NEAR(both.dimensions.y(), 0.2, 0.02) << "both blocks";
  EXPECT_NEAR(widest(both), 0.5, 0.03);
  EXPECT_NE(key(Key::kPageDown).find("smaller"), std::string::npos);
  EXPECT_NEAR(widest(doc.annotations().boxes[0].box), widest(small), 0.01);
  // Undo goes back to both blocks; the walk goes on from there.
  key(Key::kZ, KeyMods{true, false, false});
  EXPECT_NEAR(widest(doc.annotations().boxes[0].box), widest(both), 1e-9);
  EXPECT_NE(key(Key::kPageDown).find("smaller"), std::string::npos);
  EXPECT_LT(widest(doc.annotations().boxes[0].box), 0.3);
  // Another selection ends the walk.
  doc.Select({ItemKind::kNone, -1});
  EXPECT_NE(key(Key::kPageUp).find("Shift+click"), std::string::npos);
}

// U with the cursor over a surface: its normal is the scene's up, saved in scene/up.json, and
// boxes fitted from then on stand along it. A capture with gravity keeps +y.
TEST(StudioInput, UOverASurfaceMakesItHorizontal) {
  TempScene scene;
  const Eigen::Vector3d level = Eigen::Vector3d(0.2, 1.0, 0.1).normalized();  // the floor's normal
  auto height = [&](float x, float z) {
    const float floor = static_cast<float>(-(level.x() * x + level.z() * z) / level.y());
    return std::abs(x) < 0.1f && std::abs(z) < 0.1f ? floor + 0.15f : floor;
  };
  auto grey = [](float, float) { return Eigen::Vector3f(0.5f, 0.5f, 0.5f); };
  const Mesh mesh = testing::HeightField(height, grey, -1.0f, 1.0f, -1.0f, 1.0f, 0.01f);
  ScenePicker picker(mesh);
  AnnotationDocument doc(scene.dir);
  // No capture.json: no gravity; the first guess is the first camera's up, 20 degrees off.
  const Eigen::Vector3d guess(0, 1, 0);
  StudioController c(&doc, &picker, guess, false);
  ViewCamera camera;
  camera.width = 640;
  camera.height = 400;
  camera.target = {0.6, 0.0, 0.6};  // the floor, away from the block
  ViewToggles toggles;
  StudioInput input(&camera, &c, &doc, &toggles);
  InputEvent move;
  move.type = InputEvent::Type::kMove;
  move.x = 320;
  move.y = 200;
  input.Handle(move);
  const std::string status = PressKey(&input, Key::kU).status;
  EXPECT_NE(status.find("saved"), std::string::npos) << status;
  EXPECT_GT(c.up().dot(level), std::cos(1.0 * M_PI / 180)) << c.up().transpose();
  const nlohmann::json stored = ReadJsonFile(SceneLayout(scene.dir).Up());
  EXPECT_EQ(stored.at("source"), "user");
  EXPECT_NEAR(stored.at("up")[1].get<double>(), c.up().y(), 1e-9);
  EXPECT_GT(SceneUp(SceneLayout(scene.dir)).dot(level), std::cos(1.0 * M_PI / 180));
  // A fit now stands along the floor's normal.
  ViewRay down;
  down.origin = level;  // 1 m above the block's middle along the floor's normal
  down.direction = -level;
  c.Click(down, /*shift=*/true);
  ASSERT_EQ(doc.annotations().boxes.size(), 1u);
  const OrientedBox& box = doc.annotations().boxes[0].box;
  EXPECT_GT((box.rotation * Eigen::Vector3d::UnitY()).dot(level), std::cos(1.0 * M_PI / 180));
  EXPECT_NEAR(box.dimensions.y(), 0.15 * level.y(), 0.03);
  // With gravity, U changes nothing.
  CaptureInfo info;
  info.gravity_aligned = true;
  WriteCaptureInfo(SceneLayout(scene.dir).CaptureInfo(), info);
  EXPECT_NE(c.SetUpFromSurface(down).find("gravity"), std::string::npos);
  EXPECT_GT(c.up().dot(level), std::cos(1.0 * M_PI / 180));
}

// A click in the frame preview goes through that frame's camera: the ray meets the point the frame
// shows at that pixel, and Shift+click there fits the object as in the 3D view.
TEST_F(Controller, AClickInAFrameFitsWhatTheFrameShows) {
  PinholeCamera cam;
  cam.width = 320;
  cam.height = 240;
  cam.fx = cam.fy = 250;
  cam.cx = 159.5;
  cam.cy = 119.5;
  const Eigen::Vector3d object =
      truth[0].center + Eigen::Vector3d(0, 0.2 * truth[0].dimensions.y(), 0);
  // A camera 1.5 m away and 0.8 m above, looking at the object (OpenCV axes: y down).
  const Eigen::Vector3d eye = object + Eigen::Vector3d(1.2, 0.8, 0.5).normalized() * 1.5;
  const Eigen::Vector3d z = (object - eye).normalized();
  const Eigen::Vector3d x = Eigen::Vector3d::UnitY().cross(z).normalized();
  Eigen::Matrix3d r;
  r.col(0) = x;
  r.col(1) = z.cross(x);
  r.col(2) = z;
  const Rigid3d pose(Eigen::Quaterniond(r), eye);
  const Eigen::Vector2d pixel = cam.Project(pose.Inverse() * object);
  EXPECT_NEAR(pixel.x(), 159.5, 1e-6);
  const ViewRay ray = FrameRay(cam, pose, pixel.x(), pixel.y());
  EXPECT_LT((object - ray.origin).cross(ray.direction).norm(), 1e-9);  // through the object
  const Eigen::Vector2d off = cam.Project(pose.Inverse() * (object + 0.05 * x));
  const ViewRay beside = FrameRay(cam, pose, off.x(), off.y());
  EXPECT_LT((object + 0.05 * x - beside.origin).cross(beside.direction).norm(), 1e-9);
  c.Click(ray, /*shift=*/true);
  ASSERT_EQ(doc.annotations().boxes.size(), 1u);
  double best = 0;  // another object may stand in front
  for (const OrientedBox& t : truth)
    best = std::max(best, BoxIou3d(doc.annotations().boxes[0].box, t));
  EXPECT_GT(best, 0.5);
}

TEST(FitOptions, DefaultsPassAndNonsenseIsNamed) {
  FitOptions o;
  EXPECT_NO_THROW(o.Validate());
  o.max_edge_m = 0;
  try {
    o.Validate();
    ADD_FAILURE() << "max_edge_m 0 passed";
  } catch (const OptionError& e) {
    EXPECT_EQ(e.field(), "max_edge_m");
  }
}

}  // namespace
}  // namespace scenelabel

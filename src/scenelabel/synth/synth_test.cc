#include "scenelabel/synth/synth.h"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgproc.hpp>
#include <set>

#include "scenelabel/io/annotations.h"
#include "scenelabel/io/image_io.h"
#include "scenelabel/io/json_util.h"
#include "scenelabel/io/poses.h"
#include "scenelabel/io/stray_capture.h"
#include "scenelabel/synth/categories.h"
#include "scenelabel/synth/clutter_scene.h"
#include "scenelabel/synth/synth_render.h"
#include "scenelabel/synth/synth_scene.h"
#include "scenelabel/synth/synth_trajectory.h"
#include "scenelabel/util/error.h"
#include "scenelabel/util/text.h"
#include "testing/testing.h"

namespace scenelabel {
namespace {
namespace fs = std::filesystem;

SynthOptions SmallOptions(uint64_t seed) {
  SynthOptions o;
  o.seed = seed;
  o.frames = 8;
  o.color_width = 160;
  o.color_height = 120;
  o.depth_width = 64;
  o.depth_height = 48;
  return o;
}

TEST(SynthWorld, OneObjectPerClassInsideItsTrueBox) {
  SynthWorldOptions options;
  options.seed = 4;
  const SynthWorld world = BuildSynthWorld(options);
  ASSERT_EQ(world.objects.size(), 5u);
  for (size_t k = 0; k < world.objects.size(); ++k) {
    EXPECT_EQ(world.objects[k].class_id, static_cast<int>(k));
    // box, bottle, pole, pouf, stool: the bottle, the pole and the stool's disc are round.
    EXPECT_EQ(world.objects[k].round, k == 1 || k == 2 || k == 4) << k;
    const SynthSurface* surface = nullptr;
    for (const SynthSurface& s : world.surfaces) {
      if (s.instance == static_cast<int>(k) + 1) surface = &s;
    }
    ASSERT_NE(surface, nullptr);
    // Every vertex lies inside the tight box, and the box is tight (touched on each face).
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e9), hi = -lo;
    const OrientedBox& box = world.objects[k].true_box;
    for (const Eigen::Vector3f& v : surface->mesh.vertices) {
      EXPECT_TRUE(box.Contains(v.cast<double>(), 1e-5));
      const Eigen::Vector3d local = box.rotation.conjugate() * (v.cast<double>() - box.center);
      lo = lo.cwiseMin(local);
      hi = hi.cwiseMax(local);
    }
    EXPECT_LT(((hi - lo) - box.dimensions).cwiseAbs().maxCoeff(), 0.01) << k;
    EXPECT_NEAR(box.center.y() - box.dimensions.y() / 2, 0.0, 1e-6);  // on the floor
  }
}

// Every vertex of `surfaces` with `instance` lies in `box` and the box is tight on each face.
void ExpectTightBox(const SynthWorld& world, int instance, const OrientedBox& box) {
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e9), hi = -lo;
  int vertices = 0;
  for (const SynthSurface& s : world.surfaces) {
    if (s.instance != instance) continue;
    for (const Eigen::Vector3f& v : s.mesh.vertices) {
      EXPECT_TRUE(box.Contains(v.cast<double>(), 1e-4)) << instance;
      const Eigen::Vector3d local = box.rotation.conjugate() * (v.cast<double>() - box.center);
      lo = lo.cwiseMin(local);
      hi = hi.cwiseMax(local);
      ++vertices;
    }
  }
  ASSERT_GT(vertices, 0) << instance;
  EXPECT_LT(((hi - lo) - box.dimensions).cwiseAbs().maxCoeff(), 1e-4) << instance;
}

TEST(ClutterWorld, EveryModeGivesTightBoxesAndObjectsThatDoNotInterpenetrate) {
  for (int m = 0; m < kNumSeededClutterModes; ++m) {
    ClutterWorldOptions options;
    options.seed = 100 + m;
    options.mode = static_cast<ClutterMode>(m);
    const SynthWorld world = BuildClutterWorld(options);
    SCOPED_TRACE(world.layout);
    EXPECT_EQ(world.layout, ClutterModeName(options.mode));
    ASSERT_GE(world.objects.size(), 6u);
    ASSERT_LE(world.objects.size(), 8u);
    for (size_t k = 0; k < world.objects.size(); ++k) {
      const SynthObject& object = world.objects[k];
      ASSERT_GE(object.class_id, 0);
      ASSERT_LT(object.class_id, kNumClutterClasses);
      EXPECT_EQ(object.class_name, ClutterClassNames()[object.class_id]);
      ExpectTightBox(world, static_cast<int>(k) + 1, object.true_box);
      EXPECT_GE(object.true_box.center.y() - object.true_box.dimensions.y() / 2, -1e-6);
      // No other object's vertex is inside this object's box shrunk by 2 mm.
      OrientedBox inner = object.true_box;
      inner.dimensions -= Eigen::Vector3d::Constant(0.004);
      for (const SynthSurface& s : world.surfaces) {
        if (s.instance == 0 || s.instance == static_cast<int>(k) + 1) continue;
        for (const Eigen::Vector3f& v : s.mesh.vertices)
          ASSERT_FALSE(inner.Contains(v.cast<double>())) << object.class_name << " holds a vertex";
      }
    }
    const bool needs_furniture = options.mode == ClutterMode::kTable ||
                                 options.mode == ClutterMode::kShelf ||
                                 options.mode == ClutterMode::kContainer;
    const std::string wanted = options.mode == ClutterMode::kTable   ? "table"
                               : options.mode == ClutterMode::kShelf ? "shelf"
                                                                     : "open container";
    bool found = false;
    for (const SynthObject& d : world.distractors) found = found || d.class_name == wanted;
    EXPECT_EQ(found, needs_furniture);
    EXPECT_GE(world.distractors.size(), 1u);  // at least the chair
    if (options.mode == ClutterMode::kWall) EXPECT_GT(world.view.max_sweep, 0.0f);
  }
}

TEST(ClutterWorld, TheThinPoleStandsAloneAndIsSeenFromOneAndAHalfMetres) {
  ClutterWorldOptions options;
  options.seed = 3;
  options.mode = ClutterMode::kThinPole;
  const SynthWorld world = BuildClutterWorld(options);
  EXPECT_EQ(world.layout, "thin-pole");
  ASSERT_EQ(world.objects.size(), 1u);
  EXPECT_EQ(world.objects[0].class_name, "pole");
  ExpectTightBox(world, 1, world.objects[0].true_box);
  const Eigen::Vector3d size = world.objects[0].true_box.dimensions;
  EXPECT_NEAR(size.y(), 1.0, 1e-4);
  EXPECT_LE(size.x(), 0.0151);  // a 16-gon of 1.5 cm diameter
  EXPECT_GE(size.x(), 0.0147);
  EXPECT_NEAR(world.objects[0].true_box.center.y(), 0.5, 1e-4);  // standing on the floor
  EXPECT_TRUE(world.objects[0].round);  // a solid of revolution: its box's yaw is arbitrary
  EXPECT_TRUE(world.distractors.empty());
  EXPECT_FLOAT_EQ(world.view.radius, 1.5f);
  EXPECT_EQ(FindClutterMode("thin-pole"), ClutterMode::kThinPole);
}

TEST(ClutterWorld, EightSeedsShowAllEightCategoriesAndCycleThroughTheModes) {
  std::set<int> classes;
  std::set<std::string> layouts;
  for (uint64_t seed = 0; seed < 8; ++seed) {
    ClutterWorldOptions options;
    options.seed = seed;
    const SynthWorld world = BuildClutterWorld(options);
    for (const SynthObject& o : world.objects) {
      classes.insert(o.class_id);
      if (o.class_id == kPole || o.class_id == kBottle) EXPECT_TRUE(o.round) << o.class_name;
      if (o.class_id != kPole && o.class_id != kBottle && o.class_id != kFoodItem)
        EXPECT_FALSE(o.round) << o.class_name;  // food items: cans are round, packets not
    }
    layouts.insert(world.layout);
  }
  EXPECT_EQ(classes.size(), static_cast<size_t>(kNumClutterClasses));
  EXPECT_EQ(layouts.size(), static_cast<size_t>(kNumSeededClutterModes));
  EXPECT_EQ(layouts.count("thin-pole"), 0u);
  EXPECT_EQ(FindClutterMode("shelf"), ClutterMode::kShelf);
  EXPECT_FALSE(FindClutterMode("on the moon").has_value());
}

TEST(SynthTrajectory, ArkitLikeDriftWandersAndJumps) {
  TrajectoryOptions options;
  options.seed = 5;
  const std::vector<Rigid3d> truth = MakeHandheldTrajectory(options);
  DriftOptions plain;
  plain.scale_error = plain.yaw_drift_deg_per_m = plain.position_noise_m = 0;
  DriftOptions jumps = plain;
  jumps.jumps = 1;
  const std::vector<Rigid3d> jumped = AddVioDrift(truth, jumps);
  // Without any other error the one jump is the only step between odometry and truth.
  int steps = 0;
  for (size_t i = 1; i < truth.size(); ++i) {
    const double before = (jumped[i - 1].translation - truth[i - 1].translation).norm();
    const double after = (jumped[i].translation - truth[i].translation).norm();
    if (std::abs(after - before) > 1e-9) {
      ++steps;
      EXPECT_GE(after, 0.01 - 1e-9);
      EXPECT_LE(after, 0.03 * 1.05);
    }
  }
  EXPECT_EQ(steps, 1);
  DriftOptions bias = plain;
  bias.velocity_bias_walk = 0.004;
  const std::vector<Rigid3d> biased = AddVioDrift(truth, bias);
  const double end_error = (biased.back().translation - truth.back().translation).norm();
  EXPECT_GT(end_error, 0.005);
  EXPECT_LT(end_error, 0.3);
}

TEST(SynthTrajectory, AnArcOnOneSideStaysThere) {
  TrajectoryOptions options;
  options.seed = 3;
  options.center_z = 0.2;
  options.arc_center = M_PI / 2;
  options.max_sweep = 2.0;
  for (const Rigid3d& pose : MakeHandheldTrajectory(options)) {
    const double angle = std::atan2(pose.translation.z() - 0.2, pose.translation.x());
    EXPECT_GT(angle, M_PI / 2 - 1.0 - 0.05);
    EXPECT_LT(angle, M_PI / 2 + 1.0 + 0.05);
  }
}

TEST(SynthTrajectory, VioDriftGivesCentimetresOfError) {
  TrajectoryOptions options;
  options.seed = 2;
  const std::vector<Rigid3d> truth = MakeHandheldTrajectory(options);
  double walked = 0;
  for (size_t i = 1; i < truth.size(); ++i)
    walked += (truth[i].translation - truth[i - 1].translation).norm();
  EXPECT_NEAR(walked, 4.5, 0.6);
  const std::vector<Rigid3d> odometry = AddVioDrift(truth, {});
  double sum = 0;
  for (size_t i = 0; i < truth.size(); ++i)
    sum += (odometry[i].translation - truth[i].translation).squaredNorm();
  const double ate = std::sqrt(sum / truth.size());
  EXPECT_GT(ate, 0.01);
  EXPECT_LT(ate, 0.1);
  EXPECT_EQ(odometry[0].translation, truth[0].translation);
  DriftOptions none;
  none.scale_error = none.yaw_drift_deg_per_m = none.position_noise_m = 0;
  const std::vector<Rigid3d> exact = AddVioDrift(truth, none);
  EXPECT_LT((exact.back().translation - truth.back().translation).norm(), 1e-9);
}

TEST(SynthRender, NoiselessDepthMatchesTheMeshAndMasksMatchColour) {
  SynthWorldOptions options;
  options.seed = 1;
  const SynthWorld world = BuildSynthWorld(options);
  const SynthRenderer renderer(world);
  TrajectoryOptions t;
  t.seed = 1;
  t.frames = 3;
  const Rigid3d pose = MakeHandheldTrajectory(t)[1];
  PinholeCamera camera{80, 60, 60.0, 60.0, 39.5, 29.5};
  cv::Mat depth, confidence, bgr, instance;
  renderer.RenderDepth(camera, pose, 0.0, 7, &depth, &confidence);
  RayCaster caster;
  for (const SynthSurface& s : world.surfaces) caster.AddMesh(s.mesh);
  caster.Commit();
  HitImage hits;
  caster.Render(camera, pose, &hits);
  int compared = 0;
  for (int r = 0; r < camera.height; ++r) {
    for (int c = 0; c < camera.width; ++c) {
      if (confidence.at<uint8_t>(r, c) != 2) continue;  // edge pixels mix depths by design
      const float z = hits.depth[hits.Index(r, c)];
      // The 2x2 mean differs from the centre ray on slanted surfaces by at most the spread that
      // still counts as confident (see RenderDepth).
      EXPECT_NEAR(depth.at<uint16_t>(r, c) / 1000.0, z, 0.02 + 0.015 * z * z) << r << "," << c;
      ++compared;
    }
  }
  EXPECT_GT(compared, camera.width * camera.height / 2);
  renderer.RenderColor(camera, pose, &bgr, &instance);
  // Colour is rasterized, depth ray-cast: they agree but for a few pixels on edges.
  int object_pixels = 0, differ = 0;
  for (int r = 0; r < camera.height; ++r) {
    for (int c = 0; c < camera.width; ++c) {
      const int mesh = hits.mesh[hits.Index(r, c)];
      ASSERT_GE(mesh, 0);  // inside a closed room every ray hits something
      differ += instance.at<uint16_t>(r, c) != world.surfaces[mesh].instance;
      object_pixels += instance.at<uint16_t>(r, c) > 0;
    }
  }
  EXPECT_GT(object_pixels, 50);
  EXPECT_LE(differ, camera.width * camera.height / 200);
}

TEST(SynthRender, RasterizedColourMatchesRayCastColour) {
  SynthWorldOptions options;
  options.seed = 5;
  const SynthWorld world = BuildSynthWorld(options);
  const SynthRenderer renderer(world);
  TrajectoryOptions t;
  t.seed = 5;
  t.frames = 3;
  const Rigid3d pose = MakeHandheldTrajectory(t)[1];
  PinholeCamera camera{320, 240, 250.0, 250.0, 160.5, 119.0};
  cv::Mat cast, cast_ids, raster, raster_ids;
  renderer.RenderColor(camera, pose, &cast, &cast_ids, 0);
  renderer.RenderColor(camera, pose, &raster, &raster_ids, 1);
  cv::Mat diff;
  cv::absdiff(cast, raster, diff);
  const cv::Scalar mean = cv::mean(diff);
  EXPECT_LT(mean[0] + mean[1] + mean[2], 3.0);
  cv::Mat big;
  cv::cvtColor(diff, big, cv::COLOR_BGR2GRAY);
  EXPECT_LT(cv::countNonZero(big > 8), camera.width * camera.height / 100);
  EXPECT_LT(cv::countNonZero(cast_ids != raster_ids), camera.width * camera.height / 200);
}

TEST(Synth, WritesACaptureDeterministically) {
  testing::TempDir dir;
  const SynthResult a = WriteSynthCapture(dir / "a", SmallOptions(9));
  WriteSynthCapture(dir / "b", SmallOptions(9));
  EXPECT_GT(a.odometry_ate_m, 0.0);
  for (const char* file : {"odometry.csv", "camera_matrix.csv", "imu.csv", "annotations.json",
                           "ground_truth/frames.csv", "ground_truth/boxes.json"}) {
    EXPECT_EQ(ReadTextFile(dir / "a" / file), ReadTextFile(dir / "b" / file)) << file;
  }
  const cv::Mat da = ReadDepthPng(dir / "a" / "depth" / "000003.png");
  const cv::Mat db = ReadDepthPng(dir / "b" / "depth" / "000003.png");
  EXPECT_EQ(cv::countNonZero(da != db), 0);
  WriteSynthCapture(dir / "c", SmallOptions(10));
  EXPECT_NE(ReadTextFile(dir / "a" / "odometry.csv"), ReadTextFile(dir / "c" / "odometry.csv"));
  // Frame 0 of the odometry is the ARKit origin and the true pose of frame 0.
  const std::vector<FrameRecord> odometry = ReadStrayOdometry(dir / "a" / "odometry.csv", 30);
  const std::vector<FrameRecord> truth = ReadFramesCsv(dir / "a" / "ground_truth" / "frames.csv");
  EXPECT_LT(odometry[0].world_from_camera.translation.norm(), 1e-12);
  EXPECT_LT(truth[0].world_from_camera.translation.norm(), 1e-12);
  // Gravity is +y: cameras look slightly down, so their forward axis has a negative y.
  EXPECT_LT((truth[0].world_from_camera.rotation * Eigen::Vector3d::UnitZ()).y(), 0.0);
  // Loose boxes contain the true ones and rest on the floor.
  const Annotations loose = ReadAnnotations(dir / "a" / "annotations.json");
  const Annotations tight =
      ParseAnnotations(ReadJsonFile(dir / "a" / "ground_truth" / "boxes.json"), "boxes.json");
  ASSERT_EQ(loose.boxes.size(), tight.boxes.size());
  for (size_t k = 0; k < loose.boxes.size(); ++k) {
    EXPECT_GT(loose.boxes[k].box.Volume(), tight.boxes[k].box.Volume());
    const double floor = tight.boxes[k].box.center.y() - tight.boxes[k].box.dimensions.y() / 2;
    EXPECT_NEAR(loose.boxes[k].box.center.y() - loose.boxes[k].box.dimensions.y() / 2, floor - 0.01,
                1e-9);
  }
  EXPECT_THROW(WriteSynthCapture(dir / "a", SmallOptions(9)), InputError);  // exists, no --force
}

TEST(Synth, ClutterCapturesHaveLooseBoxesAsPeopleDrawThemAndTheirFurniture) {
  testing::TempDir dir;
  SynthOptions options = SmallOptions(3);
  options.preset = SynthPreset::kClutter;
  WriteSynthCapture(dir / "a", options);
  const Annotations loose = ReadAnnotations(dir / "a" / "annotations.json");
  const Annotations tight =
      ParseAnnotations(ReadJsonFile(dir / "a" / "ground_truth" / "boxes.json"), "boxes.json");
  ASSERT_EQ(loose.boxes.size(), tight.boxes.size());
  ASSERT_GE(loose.boxes.size(), 6u);
  for (size_t k = 0; k < loose.boxes.size(); ++k) {
    const OrientedBox& l = loose.boxes[k].box;
    const OrientedBox& t = tight.boxes[k].box;
    for (int a = 0; a < 3; ++a) {
      EXPECT_GE(l.dimensions[a], 0.95 * t.dimensions[a] - 1e-9);
      EXPECT_LE(l.dimensions[a], 1.2 * t.dimensions[a] + 1e-9);
    }
    EXPECT_LE(Eigen::AngleAxisd(l.rotation.conjugate() * t.rotation).angle(),
              10.0 * M_PI / 180 + 1e-9);
    const Eigen::Vector3d d = l.center - t.center;
    EXPECT_LE(std::hypot(d.x(), d.z()), 0.03 * std::sqrt(2.0) + 1e-9);
    const double bottom_shift =
        (l.center.y() - l.dimensions.y() / 2) - (t.center.y() - t.dimensions.y() / 2);
    EXPECT_GE(bottom_shift, -0.01 - 1e-9);
    EXPECT_LE(bottom_shift, 0.01 + 1e-9);
  }
  const nlohmann::json truth = ReadJsonFile(dir / "a" / "ground_truth" / "boxes.json");
  ASSERT_EQ(truth["round"].size(), tight.boxes.size());  // one flag per box
  const nlohmann::json distractors = ReadJsonFile(dir / "a" / "ground_truth" / "distractors.json");
  EXPECT_EQ(distractors["names"].size(), distractors["bounding_boxes"].size());
  EXPECT_EQ(distractors["names"][0], "table");  // seed 3 sets a table
  const DatasetMetadata metadata = ReadMetadata(dir / "a" / "metadata.json");
  ASSERT_EQ(metadata.classes.size(), static_cast<size_t>(kNumClutterClasses));
  EXPECT_EQ(metadata.classes[kFoodItem].name, "food_item");
  SynthOptions bad = options;
  bad.layout = "on the moon";
  EXPECT_EQ(testing::FieldRejected(bad), "layout");
}

}  // namespace
}  // namespace scenelabel

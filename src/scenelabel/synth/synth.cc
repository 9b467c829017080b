#include "scenelabel/synth/synth.h"

#include <chrono>
#include <cmath>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "scenelabel/io/annotations.h"
#include "scenelabel/io/image_io.h"
#include "scenelabel/io/json_util.h"
#include "scenelabel/io/ply_io.h"
#include "scenelabel/io/poses.h"
#include "scenelabel/io/scene_layout.h"
#include "scenelabel/io/stray_capture.h"
#include "scenelabel/io/video.h"
#include "scenelabel/synth/categories.h"
#include "scenelabel/synth/clutter_scene.h"
#include "scenelabel/synth/shapes.h"
#include "scenelabel/synth/synth_render.h"
#include "scenelabel/synth/synth_scene.h"
#include "scenelabel/synth/synth_trajectory.h"
#include "scenelabel/util/error.h"
#include "scenelabel/util/fs.h"
#include "scenelabel/util/progress.h"
#include "scenelabel/util/text.h"

namespace scenelabel {
namespace fs = std::filesystem;
namespace {

// ARKit's world: origin at the first camera, +y up, -z along the first camera's heading.
Rigid3d ArkitFromFloor(const Rigid3d& floor_from_first_camera) {
  Eigen::Vector3d forward = floor_from_first_camera.rotation * Eigen::Vector3d::UnitZ();
  forward.y() = 0;
  forward.normalize();
  Eigen::Matrix3d floor_from_arkit;
  floor_from_arkit.col(1) = Eigen::Vector3d::UnitY();
  floor_from_arkit.col(2) = -forward;
  floor_from_arkit.col(0) = floor_from_arkit.col(1).cross(floor_from_arkit.col(2));
  const Rigid3d f(Eigen::Quaterniond(floor_from_arkit), floor_from_first_camera.translation);
  return f.Inverse();
}

OrientedBox TransformBox(const Rigid3d& target_from_source, const OrientedBox& box) {
  OrientedBox out = box;
  out.center = target_from_source * box.center;
  out.rotation = target_from_source.rotation * box.rotation;
  return out;
}

// The user's loose box: larger than the object by a few centimetres, a little off in position and
// yaw, its bottom face on the floor.
OrientedBox LooseBox(const OrientedBox& truth, std::mt19937_64& rng, double noise) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  OrientedBox box = truth;
  for (int k = 0; k < 3; ++k) {
    box.dimensions[k] = truth.dimensions[k] * 1.08 + 0.04 + noise * 0.02 * u(rng);
  }
  const double yaw = noise * 3.0 * M_PI / 180.0 * u(rng);
  box.rotation =
      Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitY())) * truth.rotation;
  box.center.x() += noise * 0.012 * u(rng);
  box.center.z() += noise * 0.012 * u(rng);
  const double floor_y = truth.center.y() - truth.dimensions.y() / 2;
  box.center.y() = floor_y + box.dimensions.y() / 2 - 0.01;  // pushed slightly into the floor
  return box;
}

// The clutter preset's user box, as people draw one: each side -5 %..+20 % off, the centre off
// by a few centimetres (less on small objects), the yaw off by up to 10 degrees, the bottom from
// 1 cm below to 1 cm above the true one.
OrientedBox LooseClutterBox(const OrientedBox& truth, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  OrientedBox box = truth;
  for (int k = 0; k < 3; ++k) box.dimensions[k] = truth.dimensions[k] * (1.075 + 0.125 * u(rng));
  const double yaw = 10.0 * M_PI / 180.0 * u(rng);
  box.rotation =
      Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitY())) * truth.rotation;
  const Eigen::Vector3d offset(std::min(0.03, 0.15 * truth.dimensions.x()) * u(rng), 0,
                               std::min(0.03, 0.15 * truth.dimensions.z()) * u(rng));
  box.center += truth.rotation * offset;
  const double bottom = truth.center.y() - truth.dimensions.y() / 2 + 0.01 * u(rng);
  box.center.y() = bottom + box.dimensions.y() / 2;
  return box;
}

const std::vector<std::string>& ClassNames(SynthPreset preset) {
  return preset == SynthPreset::kClutter ? ClutterClassNames() : SynthClassNames();
}

PinholeCamera ColorCamera(const SynthOptions& o) {
  PinholeCamera c;
  c.width = o.color_width;
  c.height = o.color_height;
  c.fx = c.fy = 0.74 * o.color_width;  // ~69° horizontal field of view, like an iPhone
  c.cx = 0.5 * (o.color_width - 1) + 0.004 * o.color_width;
  c.cy = 0.5 * (o.color_height - 1) - 0.003 * o.color_height;
  return c;
}

double Rmse(const std::vector<Rigid3d>& a, const std::vector<Rigid3d>& b) {
  double sum = 0;
  for (size_t i = 0; i < a.size(); ++i) sum += (a[i].translation - b[i].translation).squaredNorm();
  return a.empty() ? 0.0 : std::sqrt(sum / a.size());
}

// metadata.json: the preset's classes. Simple scenes give each class its object's size (x 1.1);
// clutter scenes the class's typical size, since objects of a class vary.
DatasetMetadata SynthMetadata(const SynthWorld& world, SynthPreset preset) {
  DatasetMetadata metadata;
  const std::vector<std::string>& names = ClassNames(preset);
  for (size_t id = 0; id < names.size(); ++id) {
    ClassInfo info;
    info.class_id = static_cast<int>(id);
    info.name = names[id];
    if (preset == SynthPreset::kClutter) info.size = TypicalClutterSize(info.class_id);
    for (const SynthObject& object : world.objects) {
      if (preset == SynthPreset::kSimple && object.class_id == info.class_id)
        info.size = object.true_box.dimensions * 1.1;
    }
    metadata.classes.push_back(info);
  }
  return metadata;
}

// ground_truth/distractors.json: the furniture's true boxes (annotations.json's layout, with the
// name of each under "names").
void WriteDistractors(const fs::path& path, const SynthWorld& world,
                      const Rigid3d& arkit_from_floor) {
  Annotations boxes;
  nlohmann::json names = nlohmann::json::array();
  for (const SynthObject& d : world.distractors) {
    BoxAnnotation box;
    box.class_id = 0;
    box.box = TransformBox(arkit_from_floor, d.true_box);
    boxes.boxes.push_back(box);
    names.push_back(d.class_name);
  }
  nlohmann::json json = AnnotationsToJson(boxes);
  json["names"] = names;
  WriteJsonFile(path, json);
}

void WriteTruthFiles(const fs::path& root, const SynthWorld& world, const Rigid3d& arkit_from_floor,
                     const SynthOptions& options) {
  Annotations truth, loose;
  nlohmann::json round = nlohmann::json::array();
  std::mt19937_64 rng(options.seed * 31337 + 5);
  for (const SynthObject& object : world.objects) {
    round.push_back(object.round);
    BoxAnnotation box;
    box.class_id = object.class_id;
    box.box = TransformBox(arkit_from_floor, object.true_box);
    truth.boxes.push_back(box);
    const OrientedBox user = options.preset == SynthPreset::kClutter
                                 ? LooseClutterBox(object.true_box, rng)
                                 : LooseBox(object.true_box, rng, std::max(options.noise, 0.3));
    box.box = TransformBox(arkit_from_floor, user);
    loose.boxes.push_back(box);
  }
  WriteAnnotations(root / "annotations.json", loose);
  WriteMetadata(root / "metadata.json", SynthMetadata(world, options.preset));
  nlohmann::json truth_json = AnnotationsToJson(truth);
  truth_json["round"] = round;
  WriteJsonFile(CaptureGroundTruth(root).Boxes(), truth_json);
  if (options.preset == SynthPreset::kClutter)
    WriteDistractors(CaptureGroundTruth(root).Distractors(), world, arkit_from_floor);
  Mesh scene;
  for (const SynthSurface& s : world.surfaces) {
    Mesh m = s.mesh;
    TransformMesh(arkit_from_floor, &m);
    m.colors.assign(m.vertices.size(), s.material.base_color);
    scene.Append(m);
  }
  WriteMesh(CaptureGroundTruth(root).SceneMesh(), scene);
}

}  // namespace

void SynthOptions::Validate() const {
  if (frames < 2 || frames > 100000) throw OptionError("frames", "2..100000 frames");
  if (objects < 0 || objects > 12) throw OptionError("objects", "1..12 objects (0: the preset's)");
  if (layout != "auto" && !FindClutterMode(layout))
    throw OptionError(
        "layout",
        "auto, touching, side-by-side, stacked, table, shelf, container, wall or thin-pole");
  if (!(noise >= 0 && noise <= 10)) throw OptionError("noise", "a factor in 0..10");
  if (color_width < 16 || color_height < 16 || color_width % 2 || color_height % 2)
    throw OptionError("color_size", "even colour sizes of at least 16");
  if (depth_width < 8 || depth_height < 8) throw OptionError("depth_size", "at least 8");
  if (!(fps > 0 && fps <= 240)) throw OptionError("fps", "a frame rate in (0, 240]");
  if (!(path_length_m > 0.1 && path_length_m < 100))
    throw OptionError("path_length_m", "0.1..100 m");
}

namespace {

// The capture's camera path: the true path above the floor, the ARKit world it is written in,
// the true poses in that world and the drifting odometry the phone would report.
struct SynthPoses {
  std::vector<Rigid3d> floor_from_camera;
  Rigid3d arkit_from_floor;
  std::vector<Rigid3d> truth, odometry;
};

SynthPoses MakeSynthPoses(const SynthOptions& options, const SynthView& view) {
  TrajectoryOptions trajectory_options;
  trajectory_options.seed = options.seed;
  trajectory_options.frames = options.frames;
  trajectory_options.fps = options.fps;
  trajectory_options.path_length_m = options.path_length_m;
  if (options.preset == SynthPreset::kClutter) {
    trajectory_options.center_x = view.center.x();
    trajectory_options.center_z = view.center.y();
    trajectory_options.radius_m = view.radius;
    trajectory_options.target_height_m = view.target_height;
    trajectory_options.arc_center = view.arc_center;
    trajectory_options.max_sweep = view.max_sweep;
  }
  SynthPoses poses;
  poses.floor_from_camera = MakeHandheldTrajectory(trajectory_options);
  poses.arkit_from_floor = ArkitFromFloor(poses.floor_from_camera.front());
  poses.truth.reserve(poses.floor_from_camera.size());
  for (const Rigid3d& p : poses.floor_from_camera)
    poses.truth.push_back(poses.arkit_from_floor * p);
  DriftOptions drift;
  drift.seed = options.seed;
  drift.scale_error *= options.noise;
  drift.yaw_drift_deg_per_m *= options.noise;
  drift.position_noise_m *= options.noise;
  drift.fps = options.fps;
  if (options.preset == SynthPreset::kClutter) {
    drift.velocity_bias_walk = 0.004 * options.noise;
    drift.jumps = options.noise > 0 ? 1 + static_cast<int>(options.seed % 2) : 0;
  }
  poses.odometry = AddVioDrift(poses.truth, drift);
  return poses;
}

// odometry.csv, the true frames.csv, camera_matrix.csv and imu.csv.
void WritePoseFiles(const fs::path& root, const SynthPoses& poses, const PinholeCamera& camera,
                    const SynthOptions& options) {
  std::vector<FrameRecord> true_records, odometry_records;
  for (int i = 0; i < options.frames; ++i) {
    const double t = i / options.fps;
    true_records.push_back({t, i, poses.truth[i]});
    odometry_records.push_back({t, i, poses.odometry[i]});
  }
  WriteStrayOdometry(root / "odometry.csv", odometry_records);
  WriteFramesCsv(CaptureGroundTruth(root).Frames(), true_records);
  WriteCameraMatrixCsv(root / "camera_matrix.csv", camera.K());
  WriteImuCsv(root / "imu.csv", SimulateImu(poses.truth, options.fps));
}

SynthWorld BuildWorld(const SynthOptions& options) {
  if (options.preset == SynthPreset::kClutter) {
    ClutterWorldOptions clutter;
    clutter.seed = options.seed;
    clutter.num_objects = options.objects;
    if (options.layout != "auto") clutter.mode = *FindClutterMode(options.layout);
    return BuildClutterWorld(clutter);
  }
  SynthWorldOptions world_options;
  world_options.seed = options.seed;
  world_options.num_objects = options.objects > 0 ? options.objects : 5;
  return BuildSynthWorld(world_options);
}

// A phone's auto-exposure: the brightness of frame `i` swings by about +-15 % over seconds.
double ExposureGain(const SynthOptions& options, int i) {
  const double t = i / options.fps;
  const double phase = 0.37 * static_cast<double>(options.seed % 17);
  return 1.0 + 0.1 * std::sin(2 * M_PI * t / 6.0 + phase) +
         0.05 * std::sin(2 * M_PI * t / 2.3 + 2 * phase);
}

// Motion blur: the image moves during the exposure (a third of the frame interval) by about the
// motion of the point the camera looks at; blurred by a box filter over that extent.
void BlurLikeMotion(const PinholeCamera& camera, const std::vector<Rigid3d>& floor_from_camera,
                    int i, const Eigen::Vector3d& target, cv::Mat* bgr) {
  const size_t a = i > 0 ? i - 1 : 0, b = std::min(floor_from_camera.size() - 1, size_t(i) + 1);
  if (a == b) return;
  auto project = [&](size_t k) {
    const Eigen::Vector3d p = floor_from_camera[k].Inverse() * target;
    return Eigen::Vector2d(camera.fx * p.x() / p.z(), camera.fy * p.y() / p.z());
  };
  const Eigen::Vector2d shift = (project(b) - project(a)) / static_cast<double>(b - a) / 3.0;
  const int wx = static_cast<int>(std::lround(std::abs(shift.x()))) | 1;
  const int wy = static_cast<int>(std::lround(std::abs(shift.y()))) | 1;
  if (wx > 1 || wy > 1) cv::blur(*bgr, *bgr, cv::Size(wx, wy));
}

// rgb.mp4, depth/, confidence/ and the true instance masks, one frame at a time.
void RenderSynthFrames(const fs::path& root, const SynthWorld& world, const SynthPoses& poses,
                       const PinholeCamera& color_camera, const SynthOptions& options) {
  const PinholeCamera depth_camera = color_camera.Scaled(options.depth_width, options.depth_height);
  const SynthRenderer renderer(world);
  VideoWriter::Options video_options;
  video_options.fps = options.fps;
  video_options.crf = options.crf;
  VideoWriter video(root / "rgb.mp4", options.color_width, options.color_height, video_options);
  Progress progress("synth", options.frames);
  // Clutter captures are rasterized and shaded at half size from 1280 pixels wide up (what
  // bounds the benchmark's time; a phone's image is not sharp to the pixel either). Simple
  // captures stay ray-cast, as they always were.
  const int shading_step = options.preset == SynthPreset::kSimple ? 0
                           : options.color_width >= 1280          ? 2
                                                                  : 1;
  const Eigen::Vector3d target(world.view.center.x(), world.view.target_height,
                               world.view.center.y());
  cv::Mat bgr, instance, depth, confidence;
  for (int i = 0; i < options.frames; ++i) {
    const std::string stem = FrameStem(i);
    renderer.RenderColor(color_camera, poses.floor_from_camera[i], &bgr, &instance, shading_step);
    if (options.preset == SynthPreset::kClutter) {
      bgr.convertTo(bgr, -1, ExposureGain(options, i));
      BlurLikeMotion(color_camera, poses.floor_from_camera, i, target, &bgr);
    }
    renderer.RenderDepth(depth_camera, poses.floor_from_camera[i], options.noise,
                         options.seed * 1000003 + i, &depth, &confidence);
    video.Write(bgr);
    WritePng(root / "depth" / (stem + ".png"), depth);
    WritePng(root / "confidence" / (stem + ".png"), confidence);
    WritePng(CaptureGroundTruth(root).InstancePng(stem), instance);
    progress.Advance();
  }
  video.Close();
  progress.Finish();
}

void WriteSynthInfo(const fs::path& root, const SynthOptions& options, const SynthWorld& world,
                    const SynthResult& result) {
  nlohmann::json info = {{"seed", options.seed},
                         {"frames", options.frames},
                         {"preset", options.preset == SynthPreset::kClutter ? "clutter" : "simple"},
                         {"layout", world.layout},
                         {"objects", world.objects.size()},
                         {"noise", options.noise},
                         {"fps", options.fps},
                         {"color_size", {options.color_width, options.color_height}},
                         {"depth_size", {options.depth_width, options.depth_height}},
                         {"path_length_m", result.path_length_m},
                         {"odometry_ate_m", result.odometry_ate_m},
                         {"classes", ClassNames(options.preset)}};
  WriteJsonFile(CaptureGroundTruth(root).SynthInfo(), info);
}

}  // namespace

SynthResult WriteSynthCapture(const fs::path& out, const SynthOptions& options) {
  options.Validate();
  const auto start = std::chrono::steady_clock::now();
  StagedDir staged(out, options.force);
  const fs::path root = staged.path();
  CreateDirectories(root / "depth");
  CreateDirectories(root / "confidence");
  CreateDirectories(CaptureGroundTruth(root).InstanceDir());

  const SynthWorld world = BuildWorld(options);
  const SynthPoses poses = MakeSynthPoses(options, world.view);
  const PinholeCamera color_camera = ColorCamera(options);
  WritePoseFiles(root, poses, color_camera, options);
  WriteTruthFiles(root, world, poses.arkit_from_floor, options);
  RenderSynthFrames(root, world, poses, color_camera, options);

  SynthResult result;
  result.odometry_ate_m = Rmse(poses.odometry, poses.truth);
  for (size_t i = 1; i < poses.truth.size(); ++i) {
    result.path_length_m += (poses.truth[i].translation - poses.truth[i - 1].translation).norm();
  }
  WriteSynthInfo(root, options, world, result);
  staged.Commit();
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace scenelabel

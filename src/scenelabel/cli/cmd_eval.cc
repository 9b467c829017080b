#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "scenelabel/cli/commands.h"
#include "scenelabel/io/camera_intrinsics.h"
#include "scenelabel/io/ply_io.h"
#include "scenelabel/io/scene_layout.h"
#include "scenelabel/labels/label_eval.h"
#include "scenelabel/recon/mesh_metrics.h"
#include "scenelabel/recon/trajectory_metrics.h"
#include "scenelabel/util/error.h"

namespace scenelabel::cli {
namespace fs = std::filesystem;

namespace {

void AddTrajectory(CLI::App* eval) {
  struct Args {
    std::string estimated, truth;
    TrajectoryEvalOptions options;
    bool json = false;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = eval->add_subcommand(
      "trajectory", "ATE and RPE of an estimated trajectory against ground truth");
  cmd->add_option("estimated", args->estimated,
                  "A scene folder, trajectory.log, frames.csv-style CSV or TUM text file")
      ->required();
  cmd->add_option("ground-truth", args->truth, "The same kinds of file")->required();
  cmd->add_option("--max-time-difference", args->options.max_time_difference,
                  "Seconds, when poses are matched by timestamp")
      ->capture_default_str();
  cmd->add_option("--rpe-distance", args->options.rpe_distance_m, "Segment length for RPE, metres")
      ->capture_default_str();
  cmd->add_option("--rpe-seconds", args->options.rpe_seconds, "Segment duration for RPE, seconds")
      ->capture_default_str();
  cmd->add_flag("--json", args->json, "Print the figures as JSON");
  cmd->callback([args]() {
    ValidateOptions(args->options, {{"max_time_difference", "--max-time-difference"},
                                    {"rpe_distance_m", "--rpe-distance"},
                                    {"rpe_seconds", "--rpe-seconds"}});
    const Trajectory est = ReadTrajectory(args->estimated);
    const Trajectory gt = ReadTrajectory(args->truth);
    const TrajectoryMetrics m = EvaluateTrajectory(est, gt, args->options);
    auto opt = [](const std::optional<double>& v, double scale) { return v ? *v * scale : -1.0; };
    if (args->json) {
      const nlohmann::json j = {{"matched", m.matched},
                                {"association", m.association},
                                {"ate_rmse_m", m.ate_rmse_m},
                                {"ate_mean_m", m.ate_mean_m},
                                {"ate_max_m", m.ate_max_m},
                                {"ate_rigid_rmse_m", m.ate_rigid_rmse_m},
                                {"ate_sim_rmse_m", m.ate_sim_rmse_m},
                                {"sim_scale", m.sim_scale},
                                {"path_length_m", m.path_length_m},
                                {"rpe_trans_per_m", opt(m.rpe_trans_per_m, 1)},
                                {"rpe_rot_deg_per_m", opt(m.rpe_rot_deg_per_m, 1)},
                                {"rpe_trans_m_per_s", opt(m.rpe_trans_m_per_s, 1)},
                                {"rpe_rot_deg_per_s", opt(m.rpe_rot_deg_per_s, 1)}};
      std::printf("%s\n", j.dump().c_str());
      return;
    }
    std::printf("poses matched      %d (by %s), ground-truth path %.2f m\n", m.matched,
                m.association.c_str(), m.path_length_m);
    std::printf("ATE in scene frame %.2f cm RMSE (mean %.2f, max %.2f)\n", 100 * m.ate_rmse_m,
                100 * m.ate_mean_m, 100 * m.ate_max_m);
    std::printf("ATE after rigid    %.2f cm RMSE\n", 100 * m.ate_rigid_rmse_m);
    std::printf("ATE after sim(3)   %.2f cm RMSE (scale %.4f)\n", 100 * m.ate_sim_rmse_m,
                m.sim_scale);
    if (m.rpe_trans_per_m) {
      std::printf("RPE per metre      %.2f %% translation, %.3f deg/m rotation (%.2f m segments)\n",
                  100 * *m.rpe_trans_per_m, *m.rpe_rot_deg_per_m, args->options.rpe_distance_m);
    } else {
      std::printf("RPE per metre      n/a (path shorter than %.2f m)\n",
                  args->options.rpe_distance_m);
    }
    if (m.rpe_trans_m_per_s) {
      std::printf("RPE per second     %.2f cm/s translation, %.3f deg/s rotation\n",
                  100 * *m.rpe_trans_m_per_s, *m.rpe_rot_deg_per_s);
    } else {
      std::printf("RPE per second     n/a (no timestamps or shorter than %.1f s)\n",
                  args->options.rpe_seconds);
    }
  });
}

void AddMesh(CLI::App* eval) {
  struct Args {
    std::string mesh, reference, scene;
    double threshold = 0.02;
    double max_depth = 3.0;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = eval->add_subcommand(
      "mesh", "Accuracy and completeness of a fused mesh against a reference surface");
  cmd->add_option("mesh", args->mesh, "A scene folder (its scene/integrated.ply) or a PLY mesh")
      ->required();
  cmd->add_option("reference", args->reference,
                  "Reference mesh (PLY); default: the scene's ground_truth/scene.ply");
  cmd->add_option("--scene", args->scene,
                  "Scene whose cameras decide the observed part of the reference (default: the "
                  "scene given as mesh)");
  cmd->add_option("--threshold", args->threshold, "Completeness distance, metres")
      ->capture_default_str();
  cmd->add_option("--max-depth", args->max_depth,
                  "Reference surface farther than this from every camera is not counted")
      ->capture_default_str();
  cmd->callback([args]() {
    fs::path mesh_path = args->mesh;
    fs::path reference = args->reference;
    std::vector<Rigid3d> poses;
    PinholeCamera camera;
    fs::path scene = args->scene;
    if (fs::is_directory(mesh_path)) {
      if (scene.empty()) scene = mesh_path;
      mesh_path = SceneLayout(mesh_path).IntegratedMesh();
    }
    if (!scene.empty()) {
      const SceneLayout layout(scene);
      if (reference.empty()) reference = layout.GroundTruth().SceneMesh();
      // The observed part of the reference: what the true (else the estimated) cameras saw.
      const Trajectory t =
          ReadTrajectory(fs::exists(layout.GroundTruthFrames()) ? layout.GroundTruthFrames()
                                                                : layout.TrajectoryLog());
      for (size_t i = 0; i < t.poses.size(); i += 3) poses.push_back(t.poses[i].world_from_camera);
      camera = ReadCameraIntrinsics(layout.Intrinsics()).DepthCamera();
    }
    if (reference.empty()) throw InputError("reference", "", "expected a reference mesh");
    const Mesh mesh = ReadMesh(mesh_path);
    const Mesh ref = ReadMesh(reference);
    const MeshMetrics m = EvaluateMesh(mesh, ref, args->threshold, camera, poses, args->max_depth);
    std::printf("mesh               %s (%zu vertices)\n", mesh_path.string().c_str(),
                mesh.vertices.size());
    std::printf("accuracy           %.2f mm mean, %.2f mm median, %.2f mm 90th percentile\n",
                1000 * m.accuracy_mean_m, 1000 * m.accuracy_median_m, 1000 * m.accuracy_p90_m);
    std::printf("completeness       %.1f %% of %.2f m^2 observed reference within %.1f mm\n",
                100 * m.completeness, m.observed_area_m2, 1000 * m.threshold_m);
  });
}

void AddLabels(CLI::App* eval) {
  struct Args {
    std::string scene, gt, labelme;
    LabelEvalOptions options;
    bool json = false;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = eval->add_subcommand(
      "labels", "Mask and 2D box IoU per class of a scene's labels against ground truth");
  cmd->add_option("scene", args->scene, "A labelled scene folder")->required();
  cmd->add_option("--gt", args->gt,
                  "Folder of ground-truth instance PNGs named like the frames (default: the "
                  "scene's ground_truth/instance when there is no --labelme)");
  cmd->add_option("--labelme", args->labelme, "Folder of LabelMe JSON files, one per frame");
  cmd->add_option("--min-pixels", args->options.min_pixels,
                  "Skip ground-truth objects smaller than this in a frame")
      ->capture_default_str();
  cmd->add_flag("--amodal-boxes", args->options.amodal_boxes,
                "Score bbox_2d's amodal boxes (occlusion ignored, as the paper's boxes are) "
                "instead of the visible masks' bounds");
  cmd->add_flag("--json", args->json, "Print the figures as JSON");
  cmd->callback([args]() {
    LabelEvalOptions options = args->options;
    if (!args->gt.empty() && !args->labelme.empty())
      throw InputError("--gt/--labelme", "", "expected one of them, not both");
    options.labelme = args->labelme;
    options.gt_instances = args->gt;
    if (args->gt.empty() && args->labelme.empty())
      options.gt_instances = SceneLayout(args->scene).GroundTruth().InstanceDir();
    ValidateOptions(options,
                    {{"gt_instances/labelme", "--gt/--labelme"}, {"min_pixels", "--min-pixels"}});
    const LabelEvalResult r = EvaluateLabels(args->scene, options);
    if (!args->json) {
      std::fputs(FormatLabelTable(r).c_str(), stdout);
      return;
    }
    nlohmann::json j = {{"frames", r.frames},
                        {"mask_iou_mean", r.all.mask_iou_mean},
                        {"box_iou_mean", r.all.box_iou_mean},
                        {"mean_of_classes_mask_iou", r.mean_of_classes_mask},
                        {"mean_of_classes_box_iou", r.mean_of_classes_box},
                        {"classes", nlohmann::json::array()}};
    for (const ClassScore& c : r.classes) {
      j["classes"].push_back({{"class_id", c.class_id},
                              {"name", c.name},
                              {"samples", c.samples},
                              {"mask_iou_mean", c.mask_iou_mean},
                              {"mask_iou_std", c.mask_iou_std},
                              {"box_iou_mean", c.box_iou_mean},
                              {"box_iou_std", c.box_iou_std}});
    }
    j["objects"] = nlohmann::json::array();
    for (const ObjectScore& o : r.objects)
      j["objects"].push_back({{"gt_value", o.gt_value},
                              {"class_id", o.class_id},
                              {"label_value", o.label_value},
                              {"samples", o.samples},
                              {"mask_iou_mean", o.mask_iou_mean},
                              {"box_iou_mean", o.box_iou_mean}});
    std::printf("%s\n", j.dump(2).c_str());
  });
}

}  // namespace

void AddEvalCommand(CLI::App& app) {
  CLI::App* eval = app.add_subcommand("eval", "Measure results against ground truth");
  eval->require_subcommand(1);
  AddTrajectory(eval);
  AddMesh(eval);
  AddLabels(eval);
}

}  // namespace scenelabel::cli

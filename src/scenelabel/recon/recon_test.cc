#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <random>

#include "scenelabel/recon/features.h"
#include "scenelabel/recon/integrate.h"
#include "scenelabel/recon/mapping.h"
#include "scenelabel/recon/mesh_clean.h"
#include "scenelabel/recon/pose_graph.h"
#include "scenelabel/recon/registration.h"
#include "scenelabel/recon/scene_frames.h"
#include "scenelabel/recon/trajectory_metrics.h"
#include "scenelabel/recon/tsdf_volume.h"
#include "scenelabel/render/ray_caster.h"
#include "scenelabel/util/error.h"
#include "testing/testing.h"

namespace scenelabel {
namespace {

PinholeCamera SmallCamera() {
  PinholeCamera c;
  c.width = 160;
  c.height = 120;
  c.fx = c.fy = 140;
  c.cx = 79.5;
  c.cy = 59.5;
  return c;
}

// Depth of a sphere (centre c, radius r) seen by a camera at the origin looking down +z.
cv::Mat SphereDepth(const PinholeCamera& cam, const Eigen::Vector3d& world_from_cam_t,
                    const Eigen::Vector3d& c, double r) {
  cv::Mat depth(cam.height, cam.width, CV_32FC1, cv::Scalar(0));
  for (int v = 0; v < cam.height; ++v) {
    for (int u = 0; u < cam.width; ++u) {
      const Eigen::Vector3d d = cam.Unproject({double(u), double(v)}, 1.0).normalized();
      const Eigen::Vector3d o = world_from_cam_t;
      const double b = d.dot(o - c);
      const double disc = b * b - ((o - c).squaredNorm() - r * r);
      if (disc < 0) continue;
      const double t = -b - std::sqrt(disc);
      if (t > 0) depth.at<float>(v, u) = static_cast<float>(t * d.z());
    }
  }
  return depth;
}

TEST(TsdfVolume, SphereMeshLiesOnTheSurfaceWithOutwardNormals) {
  TsdfOptions options;
  options.voxel_size = 0.01;
  TsdfVolume volume(options);
  const PinholeCamera cam = SmallCamera();
  const Eigen::Vector3d centre(0, 0, 1.0);
  const double radius = 0.25;
  // Four views around the sphere.
  for (int k = 0; k < 4; ++k) {
    const double a = k * M_PI / 2;
    const Eigen::Vector3d eye = centre + Eigen::Vector3d(std::sin(a), 0, -std::cos(a));
    const Eigen::Matrix3d R =
        Eigen::AngleAxisd(-a, Eigen::Vector3d::UnitY()).toRotationMatrix();  // z towards centre
    Rigid3d pose(Eigen::Quaterniond(R), eye);
    // Depth in the camera frame: render with the sphere expressed in camera coordinates.
    const Eigen::Vector3d c_cam = pose.Inverse() * centre;
    const cv::Mat depth = SphereDepth(cam, Eigen::Vector3d::Zero(), c_cam, radius);
    cv::Mat color(cam.height, cam.width, CV_8UC3, cv::Scalar(10, 200, 30));
    volume.Integrate(depth, cam, color, cam, pose);
  }
  const Mesh mesh = volume.ExtractMesh(1.0f);
  ASSERT_GT(mesh.triangles.size(), 1000u);
  ASSERT_TRUE(mesh.HasNormals());
  ASSERT_TRUE(mesh.HasColors());
  double max_error = 0, mean_error = 0;
  int outward = 0, inward = 0;
  for (size_t i = 0; i < mesh.vertices.size(); ++i) {
    const Eigen::Vector3d p = mesh.vertices[i].cast<double>();
    const double e = std::abs((p - centre).norm() - radius);
    max_error = std::max(max_error, e);
    mean_error += e;
    outward += mesh.normals[i].cast<double>().dot((p - centre).normalized()) > 0.5;
    inward += mesh.normals[i].cast<double>().dot((p - centre).normalized()) < -0.5;
  }
  mean_error /= mesh.vertices.size();
  EXPECT_LT(mean_error, 0.002);
  EXPECT_LT(max_error, 0.01);
  // Normals point into free space; sideways only where the views end (silhouettes).
  EXPECT_GT(outward, 0.95 * mesh.vertices.size());
  EXPECT_EQ(inward, 0);
  // Colour is BGR in, RGB out.
  EXPECT_NEAR(mesh.colors[0].x(), 30 / 255.0, 0.02);
  EXPECT_NEAR(mesh.colors[0].y(), 200 / 255.0, 0.02);
  // A voxel at the centre is behind the surface (unobserved or negative), one in front positive.
  const auto [front, w] = volume.Sample(centre - Eigen::Vector3d(0, 0, radius + 0.02));
  EXPECT_GT(w, 0);
  EXPECT_NEAR(front, 0.02, 0.005);
}

// Depth of a vertical rod (axis along the camera's y through c, radius r) seen from the origin.
cv::Mat RodDepth(const PinholeCamera& cam, const Eigen::Vector3d& c, double r) {
  cv::Mat depth(cam.height, cam.width, CV_32FC1, cv::Scalar(0));
  for (int v = 0; v < cam.height; ++v) {
    for (int u = 0; u < cam.width; ++u) {
      const Eigen::Vector3d d = cam.Unproject({double(u), double(v)}, 1.0);  // z = 1
      const double a = d.x() * d.x() + 1.0, b = -2 * (d.x() * c.x() + c.z());
      const double disc = b * b - 4 * a * (c.x() * c.x() + c.z() * c.z() - r * r);
      if (disc >= 0) depth.at<float>(v, u) = static_cast<float>((-b - std::sqrt(disc)) / (2 * a));
    }
  }
  return depth;
}

// The median distance of a mesh's vertices from the vertical axis through `centre`.
double MedianRadius(const Mesh& mesh, const Eigen::Vector3d& centre) {
  std::vector<double> r;
  for (const Eigen::Vector3f& v : mesh.vertices)
    r.push_back(std::hypot(v.x() - centre.x(), v.z() - centre.z()));
  std::nth_element(r.begin(), r.begin() + r.size() / 2, r.end());
  return r.empty() ? 0.0 : r[r.size() / 2];
}

TEST(TsdfVolume, AShortBandBehindTheSurfaceKeepsAThinRodThin) {
  const PinholeCamera cam = SmallCamera();
  const Eigen::Vector3d centre(0, 0, 0.6);
  const double radius = 0.008;  // 1.6 cm across, about four pixels; the truncation is 1.2 cm
  auto fused_radius = [&](double behind_voxels) {
    TsdfOptions options;
    options.voxel_size = 0.003;
    options.behind_voxels = behind_voxels;
    TsdfVolume volume(options);
    for (int k = 0; k < 12; ++k) {  // views all around the rod
      const double a = k * M_PI / 6;
      const Eigen::Vector3d eye = centre + 0.6 * Eigen::Vector3d(std::sin(a), 0, -std::cos(a));
      const Rigid3d pose(Eigen::Quaterniond(Eigen::AngleAxisd(-a, Eigen::Vector3d::UnitY())), eye);
      volume.Integrate(RodDepth(cam, pose.Inverse() * centre, radius), cam, cv::Mat(), cam, pose);
    }
    return MedianRadius(volume.ExtractMesh(1.0f), centre);
  };
  const double symmetric = fused_radius(0.0), short_band = fused_radius(2.0);
  EXPECT_GT(symmetric - radius, 0.001) << symmetric;  // widened by the far side's views
  EXPECT_LT(std::abs(short_band - radius), std::abs(symmetric - radius) / 2) << short_band;
}

TEST(TsdfVolume, EmptyDepthAddsNothingAndMeshIsEmpty) {
  TsdfVolume volume(TsdfOptions{});
  const PinholeCamera cam = SmallCamera();
  cv::Mat depth(cam.height, cam.width, CV_32FC1, cv::Scalar(0));
  volume.Integrate(depth, cam, cv::Mat(), cam, Rigid3d());
  EXPECT_EQ(volume.num_blocks(), 0u);
  EXPECT_TRUE(volume.ExtractMesh().triangles.empty());
}

using testing::FieldRejected;

TEST(TsdfOptions, RejectsNonsense) {
  TsdfOptions o;
  EXPECT_EQ(FieldRejected(o), "");
  o.voxel_size = 0;
  EXPECT_EQ(FieldRejected(o), "voxel_size");
  o = TsdfOptions();
  o.max_depth = 0.05;
  EXPECT_EQ(FieldRejected(o), "max_depth");
  o = TsdfOptions();
  o.behind_voxels = 0.5;
  EXPECT_EQ(FieldRejected(o), "behind_voxels");
  o.behind_voxels = o.truncation_voxels + 1;
  EXPECT_EQ(FieldRejected(o), "behind_voxels");
}

TEST(MappingOptions, DefaultsPassAndEachFieldIsNamed) {
  MappingOptions o;
  EXPECT_EQ(FieldRejected(o), "");
  o.keyframe_translation_m = std::nan("");
  EXPECT_EQ(FieldRejected(o), "keyframe_translation_m");
  o = MappingOptions();
  o.min_fitness = 1.5;
  EXPECT_EQ(FieldRejected(o), "min_fitness");
  o = MappingOptions();
  o.gravity_sigma_deg = 0;
  EXPECT_EQ(FieldRejected(o), "gravity_sigma_deg");
  o = MappingOptions();
  o.odometry_jump_m = -0.01;
  EXPECT_EQ(FieldRejected(o), "odometry_jump_m");
  o = MappingOptions();
  o.wide_loop_gate_m = 0;
  EXPECT_EQ(FieldRejected(o), "wide_loop_gate_m");
  o = MappingOptions();
  o.loop_max_rotation_deg = 0;
  EXPECT_EQ(FieldRejected(o), "loop_max_rotation_deg");
  o = MappingOptions();
  o.refine_registration_sigma_m = std::nan("");
  EXPECT_EQ(FieldRejected(o), "refine_registration_sigma_m");
  o = MappingOptions();
  o.registration.iterations = {};
  EXPECT_EQ(FieldRejected(o), "registration.iterations");
  o = MappingOptions();
  o.registration.max_depth = o.registration.min_depth;
  EXPECT_EQ(FieldRejected(o), "registration.max_depth");
}

// A hand-held path (2 cm a frame, curving and speeding up, 1 mm of noise) with two jumps: each
// is found at its step with its size, and nothing else is.
TEST(FindOdometryJumps, FindsEachJumpAtItsStepAndNothingInSmoothMotion) {
  std::vector<Rigid3d> poses;
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, 0.0003);
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  for (int i = 0; i < 200; ++i) {
    const double a = 0.02 * i, speed = 0.015 + 0.01 * std::sin(0.05 * i);
    p += speed * Eigen::Vector3d(std::cos(a), 0.1 * std::sin(3 * a), std::sin(a)) +
         Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
    if (i == 60) p += Eigen::Vector3d(0.012, 0.0, -0.004);    // the step 59 -> 60
    if (i == 150) p += Eigen::Vector3d(-0.02, 0.005, 0.018);  // the step 149 -> 150
    poses.emplace_back(Eigen::Quaterniond::Identity(), p);
  }
  std::vector<double> timestamps;
  for (int i = 0; i < 200; ++i) timestamps.push_back(i / 30.0);
  const std::vector<double> jumps = FindOdometryJumps(poses, timestamps, 0.005);
  ASSERT_EQ(jumps.size(), 199u);
  for (int i = 0; i < 199; ++i) {
    if (i == 59) {
      EXPECT_NEAR(jumps[i], std::hypot(0.012, 0.004), 0.003);
    } else if (i == 149) {
      EXPECT_NEAR(jumps[i], std::sqrt(0.02 * 0.02 + 0.005 * 0.005 + 0.018 * 0.018), 0.003);
    } else {
      EXPECT_EQ(jumps[i], 0.0) << "step " << i;
    }
  }
  // Without timestamps the steps are taken as equally long: the same jumps.
  const std::vector<double> untimed = FindOdometryJumps(poses, {}, 0.005);
  ASSERT_EQ(untimed.size(), jumps.size());
  for (size_t i = 0; i < jumps.size(); ++i) EXPECT_NEAR(untimed[i], jumps[i], 1e-9) << i;
  // A dropped frame (100) makes the step from 99 to 101 twice as long, and its timestamp says so:
  // no jump. Taken as one frame's step, it would be one.
  std::vector<Rigid3d> dropped = poses;
  std::vector<double> dropped_times = timestamps;
  dropped.erase(dropped.begin() + 100);
  dropped_times.erase(dropped_times.begin() + 100);
  const std::vector<double> timed = FindOdometryJumps(dropped, dropped_times, 0.005);
  EXPECT_EQ(timed[99], 0.0);
  EXPECT_GT(timed[59], 0.0);
  EXPECT_GT(timed[148], 0.0);
  EXPECT_EQ(std::count_if(timed.begin(), timed.end(), [](double j) { return j > 0; }), 2);
  EXPECT_GT(FindOdometryJumps(dropped, {}, 0.005)[99], 0.0);
  // Fewer than four poses have no step with neighbours on both sides.
  EXPECT_EQ(FindOdometryJumps({poses[0], poses[1], poses[2]}, {}, 0.005),
            std::vector<double>(2, 0.0));
}

TEST(IntegrateOptions, NestedFieldsArePrefixed) {
  IntegrateOptions o;
  EXPECT_EQ(FieldRejected(o), "");
  o.tsdf.truncation_voxels = 100;
  EXPECT_EQ(FieldRejected(o), "tsdf.truncation_voxels");
  o = IntegrateOptions();
  o.frames.confidence_threshold = 3;
  EXPECT_EQ(FieldRejected(o), "frames.confidence_threshold");
  o = IntegrateOptions();
  o.mapping.keyframe_max_gap = 0;
  EXPECT_EQ(FieldRejected(o), "mapping.keyframe_max_gap");
  o = IntegrateOptions();
  o.fuse_every = 0;
  EXPECT_EQ(FieldRejected(o), "fuse_every");
}

TEST(VoxelSizeForDepth, HalfAPercentOrTwoDepthPixelsWithinThreeToTenMillimetres) {
  EXPECT_DOUBLE_EQ(VoxelSizeForDepth(1.6, 212.0), 0.008);      // phone depth: 0.5 % is finer
  EXPECT_NEAR(VoxelSizeForDepth(1.12, 517.3), 0.00433, 1e-5);  // 640x480: two pixels are finer
  EXPECT_DOUBLE_EQ(VoxelSizeForDepth(3.0, 212.0), 0.01);       // far: 1 cm at most
  EXPECT_DOUBLE_EQ(VoxelSizeForDepth(0.3, 517.3), 0.003);      // near: 3 mm at least
  EXPECT_DOUBLE_EQ(VoxelSizeForDepth(1.0, 0.0), 0.005);        // no focal length: 0.5 %
}

Rigid3d Pose(double yaw_deg, const Eigen::Vector3d& t) {
  return Rigid3d(
      Eigen::Quaterniond(Eigen::AngleAxisd(yaw_deg * M_PI / 180, Eigen::Vector3d::UnitY())), t);
}

TEST(PoseGraph, RecoversAChainFromRelativeMeasurementsAndRejectsAWrongLoop) {
  std::vector<Rigid3d> truth;
  for (int i = 0; i < 10; ++i)
    truth.push_back(Pose(10.0 * i, Eigen::Vector3d(0.1 * i, 0, 0.02 * i * i)));
  PoseGraph graph;
  // Start from a drifted guess.
  for (int i = 0; i < 10; ++i)
    graph.world_from_node.push_back(Pose(12.0 * i, truth[i].translation * 1.1));
  graph.world_from_node[0] = truth[0];
  auto edge = [&](int a, int b, const Rigid3d& m, bool robust) {
    PoseGraphEdge e;
    e.source = a;
    e.target = b;
    e.target_from_source = m;
    e.sqrt_information = SqrtInformationFromSigmas(0.01, 0.01);
    e.robust = robust;
    graph.edges.push_back(e);
  };
  for (int i = 1; i < 10; ++i) edge(i - 1, i, truth[i].Inverse() * truth[i - 1], false);
  edge(0, 9, truth[9].Inverse() * truth[0], true);
  // A wrong loop: 30 cm off.
  edge(2, 7,
       Rigid3d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0.3, 0, 0)) *
           (truth[7].Inverse() * truth[2]),
       true);
  const PoseGraphSummary s = OptimizePoseGraph(&graph);
  for (int i = 0; i < 10; ++i) {
    EXPECT_LT((graph.world_from_node[i].translation - truth[i].translation).norm(), 0.01) << i;
    EXPECT_LT(RotationAngle(graph.world_from_node[i].rotation, truth[i].rotation), 0.01) << i;
  }
  EXPECT_LT(s.edge_chi2[9], 1.0);     // the true loop fits
  EXPECT_GT(s.edge_chi2[10], 100.0);  // the wrong one stands out
}

TEST(PoseGraph, GravityPriorKeepsUpDirection) {
  PoseGraph graph;
  graph.world_from_node = {Rigid3d(), Rigid3d()};
  graph.up_in_camera = {Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitY()};
  PoseGraphEdge e;
  e.source = 0;
  e.target = 1;
  // A measurement that tilts node 1 by 2 degrees about x, weakly weighted in rotation.
  e.target_from_source =
      Rigid3d(Eigen::Quaterniond(Eigen::AngleAxisd(0.035, Eigen::Vector3d::UnitX())),
              Eigen::Vector3d::Zero());
  e.sqrt_information = SqrtInformationFromSigmas(0.1, 0.01);
  graph.edges.push_back(e);
  OptimizePoseGraph(&graph);
  const Eigen::Vector3d up =
      graph.world_from_node[1].rotation.conjugate() * Eigen::Vector3d::UnitY();
  EXPECT_GT(up.y(), std::cos(0.005));
}

TEST(PoseGraph, EdgeResidualIsZeroForConsistentPoses) {
  const Rigid3d a = Pose(20, {1, 2, 3}), b = Pose(-35, {0.5, -1, 2});
  PoseGraphEdge e;
  e.target_from_source = b.Inverse() * a;
  EXPECT_LT(EdgeResidual(e, a, b).norm(), 1e-12);
  e.target_from_source.translation.x() += 0.01;
  EXPECT_NEAR(EdgeResidual(e, a, b).norm(), 0.01, 1e-9);
}

Trajectory Line(int n, double step, double offset_x, double yaw_per_step_deg = 0) {
  Trajectory t;
  t.path = "line";
  for (int i = 0; i < n; ++i) {
    TimedPose p;
    p.timestamp = 0.1 * i;
    p.frame = i;
    p.world_from_camera = Pose(yaw_per_step_deg * i, Eigen::Vector3d(offset_x, 0, step * i));
    t.poses.push_back(p);
  }
  return t;
}

TEST(TrajectoryMetrics, HandComputedFigures) {
  // Ground truth: 21 poses, 5 cm apart along z (1 m), 0.1 s apart.
  const Trajectory gt = Line(21, 0.05, 0.0);
  // A constant 1 cm offset: ATE 1 cm as given, 0 after a rigid fit, RPE 0.
  TrajectoryMetrics m = EvaluateTrajectory(Line(21, 0.05, 0.01), gt);
  EXPECT_EQ(m.matched, 21);
  EXPECT_EQ(m.association, "frame");
  EXPECT_NEAR(m.ate_rmse_m, 0.01, 1e-9);
  EXPECT_NEAR(m.ate_rigid_rmse_m, 0.0, 1e-9);
  EXPECT_NEAR(m.path_length_m, 1.0, 1e-9);
  ASSERT_TRUE(m.rpe_trans_per_m);
  EXPECT_NEAR(*m.rpe_trans_per_m, 0.0, 1e-9);
  // Scale error 2 %: steps of 5.1 cm. Position error at pose i is 0.001 i; RMSE over
  // i = 0..20 is 0.001 sqrt(sum i^2 / 21) = 0.001 sqrt(2870 / 21).
  m = EvaluateTrajectory(Line(21, 0.051, 0.0), gt);
  EXPECT_NEAR(m.ate_rmse_m, 0.001 * std::sqrt(2870.0 / 21.0), 1e-9);
  EXPECT_NEAR(m.ate_sim_rmse_m, 0.0, 1e-9);
  EXPECT_NEAR(m.sim_scale, 0.05 / 0.051, 1e-9);
  // The only 1 m segment (pose 0 to 20) is 2 cm too long: RPE 2 % per metre. Per second: each
  // 1 s segment (10 poses, 0.5 m) is 1 cm too long: 1 cm/s.
  ASSERT_TRUE(m.rpe_trans_per_m);
  EXPECT_NEAR(*m.rpe_trans_per_m, 0.02, 1e-9);
  ASSERT_TRUE(m.rpe_trans_m_per_s);
  EXPECT_NEAR(*m.rpe_trans_m_per_s, 0.01, 1e-9);
}

TEST(TrajectoryMetrics, MatchesByTimestampAndRejectsTooFewMatches) {
  Trajectory gt = Line(11, 0.1, 0.0);
  Trajectory est = Line(11, 0.1, 0.0);
  for (auto& p : est.poses) {
    p.frame.reset();
    *p.timestamp += 0.005;
  }
  for (auto& p : gt.poses) p.frame.reset();
  TrajectoryMetrics m = EvaluateTrajectory(est, gt);
  EXPECT_EQ(m.association, "timestamp");
  EXPECT_EQ(m.matched, 11);
  for (auto& p : est.poses) *p.timestamp += 1000;
  EXPECT_THROW(EvaluateTrajectory(est, gt), InputError);
}

// A scene of quads rendered with Embree into registration frames: depth, and grey from a
// texture function of the world point.
class QuadScene {
 public:
  void Quad(Eigen::Vector3f a, Eigen::Vector3f b, Eigen::Vector3f c, Eigen::Vector3f d) {
    const int base = static_cast<int>(mesh_.vertices.size());
    mesh_.vertices.insert(mesh_.vertices.end(), {a, b, c, d});
    mesh_.triangles.emplace_back(base, base + 1, base + 2);
    mesh_.triangles.emplace_back(base, base + 2, base + 3);
  }
  void Commit() {
    caster_.AddMesh(mesh_);
    caster_.Commit();
  }
  template <typename Texture>
  RgbdFrame Render(const PinholeCamera& cam, const Rigid3d& pose, Texture texture) const {
    HitImage hits;
    caster_.Render(cam, pose, &hits);
    RgbdFrame f;
    f.camera = cam;
    f.depth = cv::Mat(cam.height, cam.width, CV_32FC1, cv::Scalar(0));
    f.gray = cv::Mat(cam.height, cam.width, CV_32FC1, cv::Scalar(0));
    for (int v = 0; v < cam.height; ++v) {
      for (int u = 0; u < cam.width; ++u) {
        const size_t k = hits.Index(v, u);
        if (hits.depth[k] <= 0) continue;
        f.depth.at<float>(v, u) = hits.depth[k];
        f.gray.at<float>(v, u) = static_cast<float>(
            texture(pose * cam.Unproject({double(u), double(v)}, hits.depth[k])));
      }
    }
    return f;
  }

 private:
  Mesh mesh_;
  RayCaster caster_;
};

TEST(Registration, HybridOdometryRecoversAKnownMotion) {
  // A textured room with a box and a slanted panel.
  QuadScene room;
  room.Quad({-2, -1, 3}, {2, -1, 3}, {2, 1.5, 3}, {-2, 1.5, 3});                  // back wall
  room.Quad({-2, 1, 0}, {2, 1, 0}, {2, 1, 3}, {-2, 1, 3});                        // floor
  room.Quad({-1, -1, 0}, {-1, -1, 3}, {-1, 1, 3}, {-1, 1, 0});                    // left wall
  room.Quad({0.2, 0.2, 1.5}, {0.6, 0.2, 1.5}, {0.6, 1, 1.5}, {0.2, 1, 1.5});      // a box: front,
  room.Quad({0.2, 0.2, 1.5}, {0.2, 0.2, 1.9}, {0.6, 0.2, 1.9}, {0.6, 0.2, 1.5});  // top,
  room.Quad({0.2, 0.2, 1.5}, {0.2, 1, 1.5}, {0.2, 1, 1.9}, {0.2, 0.2, 1.9});      // side
  room.Quad({-0.6, 0.5, 1.2}, {-0.3, 0.5, 1.2}, {-0.3, 1, 1.0}, {-0.6, 1, 1.0});  // a slanted panel
  room.Commit();
  const PinholeCamera cam = SmallCamera();
  auto render = [&](const Rigid3d& pose) {
    return room.Render(cam, pose, [](const Eigen::Vector3d& p) {
      return 0.5 + 0.25 * std::sin(9 * p.x()) * std::cos(7 * p.y()) + 0.2 * std::sin(5 * p.z());
    });
  };
  const Rigid3d a = Pose(0, {0, 0, 0});
  const Rigid3d b = Pose(3, {0.04, -0.01, 0.03});
  RegistrationOptions options;
  const RegistrationFrame fa(render(a), options), fb(render(b), options);
  const Rigid3d truth = b.Inverse() * a;  // target b from source a
  // From a prior off by 1.5 cm and 1 degree, as device odometry between keyframes can be.
  const Rigid3d prior = Pose(1, {0.01, 0.005, -0.01}) * truth;
  const RegistrationResult r = Register(fa, fb, prior, options);
  ASSERT_TRUE(r.converged);
  EXPECT_LT((r.target_from_source.translation - truth.translation).norm(), 0.003);
  EXPECT_LT(RotationAngle(r.target_from_source.rotation, truth.rotation), 0.003);
  EXPECT_GT(r.stats.fitness, 0.95);
  EXPECT_GT(r.stats.overlap, 0.7);
  // The same with ICP on depth only.
  RegistrationOptions geometric = options;
  geometric.method = RegistrationMethod::kGeometric;
  geometric.icp_voxel = 0.01;
  const RegistrationFrame ga(render(a), geometric), gb(render(b), geometric);
  const RegistrationResult g = Register(ga, gb, Rigid3d(), geometric);
  ASSERT_TRUE(g.converged);
  EXPECT_LT((g.target_from_source.translation - truth.translation).norm(), 0.005);
  EXPECT_LT(RotationAngle(g.target_from_source.rotation, truth.rotation), 0.005);
}

TEST(Features, PnpOnOrbMatchesRecoversAWideMotion) {
  // A room whose walls carry a blocky random texture (corners for ORB), seen from two poses
  // 25 cm and 12 degrees apart: too far for dense registration from identity.
  QuadScene room;
  room.Quad({-3, -2, 3}, {3, -2, 3}, {3, 2, 3}, {-3, 2, 3});
  room.Quad({-3, 1, 0}, {3, 1, 0}, {3, 1, 3}, {-3, 1, 3});
  room.Quad({-1.5, -2, 0}, {-1.5, -2, 3}, {-1.5, 2, 3}, {-1.5, 2, 0});
  room.Commit();
  PinholeCamera cam;
  cam.width = 320;
  cam.height = 240;
  cam.fx = cam.fy = 260;
  cam.cx = 159.5;
  cam.cy = 119.5;
  auto texture = [](const Eigen::Vector3d& p) {
    const auto cell = [](double x) { return static_cast<int64_t>(std::floor(x / 0.06)); };
    uint64_t h = static_cast<uint64_t>(cell(p.x()) * 73856093 ^ cell(p.y()) * 19349663 ^
                                       cell(p.z()) * 83492791);
    h ^= h >> 13;
    h *= 0x5bd1e995;
    h ^= h >> 15;
    return 0.15f + 0.7f * static_cast<float>(h % 1000) / 1000.0f;
  };
  auto render = [&](const Rigid3d& pose) { return room.Render(cam, pose, texture); };
  const Rigid3d a = Pose(0, {0, 0, 0});
  const Rigid3d b = Pose(12, {0.25, 0.0, 0.05});
  const Features fa = ComputeFeatures(render(a)), fb = ComputeFeatures(render(b));
  ASSERT_GT(fa.descriptors.rows, 100);
  int matches = 0;
  const std::optional<Rigid3d> guess = FeaturePose(fa, fb, cam, &matches);
  ASSERT_TRUE(guess.has_value()) << matches << " matches";
  const Rigid3d truth = b.Inverse() * a;
  EXPECT_LT((guess->translation - truth.translation).norm(), 0.03);
  EXPECT_LT(RotationAngle(guess->rotation, truth.rotation), 1.5 * M_PI / 180);
  // Depth-only frames have no features, and no pose comes from them.
  RgbdFrame depth_only = render(a);
  depth_only.gray.release();
  EXPECT_EQ(ComputeFeatures(depth_only).descriptors.rows, 0);
  EXPECT_FALSE(FeaturePose(ComputeFeatures(depth_only), fb, cam, &matches).has_value());
}

TEST(RemoveSmallComponents, DropsFloatersAndCompactsVertices) {
  Mesh mesh;
  auto strip = [&](int triangles, float x0) {  // a connected strip of triangles
    const int base = static_cast<int>(mesh.vertices.size());
    for (int i = 0; i < triangles + 2; ++i)
      mesh.vertices.emplace_back(x0 + 0.01f * i, float(i % 2), 0.f);
    for (int i = 0; i < triangles; ++i)
      mesh.triangles.emplace_back(base + i, base + i + 1, base + i + 2);
  };
  strip(150, 0.f);
  strip(5, 10.f);
  strip(3, 20.f);
  mesh.ComputeVertexNormals();
  const MeshCleanStats s = RemoveSmallComponents(&mesh, 100);
  EXPECT_EQ(s.components, 3u);
  EXPECT_EQ(s.removed_components, 2u);
  EXPECT_EQ(s.removed_triangles, 8u);
  EXPECT_EQ(mesh.triangles.size(), 150u);
  EXPECT_EQ(mesh.vertices.size(), 152u);
  EXPECT_EQ(mesh.normals.size(), 152u);
  for (const auto& t : mesh.triangles) EXPECT_LT(t.maxCoeff(), 152);
}

TEST(FilterDepthEdges, DropsPixelsOnDepthStepsOnly) {
  cv::Mat depth(10, 10, CV_32FC1, cv::Scalar(1.0f));
  depth(cv::Rect(5, 0, 5, 10)).setTo(2.0f);  // a 1 m step between columns 4 and 5
  depth.at<float>(0, 0) = 0.0f;              // invalid stays invalid, neighbours unaffected
  FilterDepthEdges(&depth, 0.04);
  for (int row = 0; row < 10; ++row) {
    for (int col = 0; col < 10; ++col) {
      const bool edge = col == 4 || col == 5;
      if (row == 0 && col == 0)
        EXPECT_EQ(depth.at<float>(row, col), 0.0f);
      else if (edge)
        EXPECT_EQ(depth.at<float>(row, col), 0.0f) << row << "," << col;
      else
        EXPECT_GT(depth.at<float>(row, col), 0.0f) << row << "," << col;
    }
  }
}

TEST(MeasureAlignment, ScoresIdentityAndAWrongPose) {
  RgbdFrame f;
  f.camera = SmallCamera();
  f.depth = cv::Mat(f.camera.height, f.camera.width, CV_32FC1, cv::Scalar(1.5f));
  Matrix6d info;
  AlignmentStats s = MeasureAlignment(f, f, Rigid3d(), 0.02, 1, &info);
  EXPECT_DOUBLE_EQ(s.overlap, 1.0);
  EXPECT_DOUBLE_EQ(s.fitness, 1.0);
  EXPECT_DOUBLE_EQ(s.rmse, 0.0);
  EXPECT_NEAR(info(3, 3), 1.0, 1e-12);  // translation block: one per inlier
  // Moved 5 cm along the optical axis: no pixel within 2 cm of the plane.
  s = MeasureAlignment(f, f, Rigid3d(Eigen::Quaterniond::Identity(), {0, 0, 0.05}), 0.02, 1);
  EXPECT_GT(s.overlap, 0.9);
  EXPECT_EQ(s.inliers, 0);
}

}  // namespace
}  // namespace scenelabel

// Pose-graph optimisation with Ceres: relative-pose edges (odometry, registration, loop closures;
// loops under a robust Cauchy loss), an optional gravity prior per node, one node held fixed.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "scenelabel/geometry/rigid3d.h"
#include "scenelabel/recon/registration.h"

namespace scenelabel {

struct PoseGraphEdge {
  int source = 0;
  int target = 0;
  Rigid3d target_from_source;
  // Square-root information of the residual [rotation (2 * quaternion vector), translation],
  // expressed in the target frame: residual = sqrt_information * r, cost = |residual|^2 / 2.
  Matrix6d sqrt_information = Matrix6d::Identity();
  bool robust = false;  // under a Cauchy loss (loop closures)
  bool active = true;   // inactive edges are ignored
};

struct PoseGraph {
  std::vector<Rigid3d> world_from_node;
  std::vector<PoseGraphEdge> edges;
  // Optional prior on each node's "up" direction seen in its camera frame (unit vector).
  std::vector<std::optional<Eigen::Vector3d>> up_in_camera;
  Eigen::Vector3d world_up = Eigen::Vector3d::UnitY();
  double gravity_sigma_rad = 0.003;
  int fixed_node = 0;
};

struct PoseGraphSummary {
  double initial_cost = 0.0;
  double final_cost = 0.0;
  int iterations = 0;
  std::vector<double> edge_chi2;  // per edge: |sqrt_information * r|^2 at the solution
};

// Square-root information for a residual with these standard deviations.
Matrix6d SqrtInformationFromSigmas(double rotation_rad, double translation_m);
// Square-root information from a per-correspondence information (RegistrationResult), scaled so
// that one correspondence-equivalent has positional standard deviation `sigma_m`.
Matrix6d SqrtInformationFromRegistration(const Matrix6d& information, double sigma_m);

// The residual of one edge for given node poses (for diagnostics and tests).
Eigen::Matrix<double, 6, 1> EdgeResidual(const PoseGraphEdge& edge,
                                         const Rigid3d& world_from_source,
                                         const Rigid3d& world_from_target);

// Optimises graph->world_from_node in place.
PoseGraphSummary OptimizePoseGraph(PoseGraph* graph, double cauchy_scale = 3.0,
                                   int max_iterations = 100);

}  // namespace scenelabel

#include "scenelabel/recon/pose_graph.h"

#include <ceres/ceres.h>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <memory>

#include "scenelabel/util/error.h"

namespace scenelabel {

Matrix6d SqrtInformationFromSigmas(double rotation_rad, double translation_m) {
  Matrix6d m = Matrix6d::Zero();
  for (int i = 0; i < 3; ++i) {
    m(i, i) = 1.0 / rotation_rad;
    m(i + 3, i + 3) = 1.0 / translation_m;
  }
  return m;
}

Matrix6d SqrtInformationFromRegistration(const Matrix6d& information, double sigma_m) {
  const Matrix6d info = 0.5 * (information + information.transpose()) / (sigma_m * sigma_m);
  Eigen::LLT<Matrix6d> llt(info + 1e-9 * Matrix6d::Identity());
  if (llt.info() != Eigen::Success) return SqrtInformationFromSigmas(0.01, sigma_m);
  return llt.matrixU();  // info = U^T U, so |U r|^2 = r^T info r
}

namespace {

// Residual of predicted target_from_source against the measurement, as the left error
// E = predicted * measured^-1 (in the target frame): [2 * vec(q_E), t_E].
template <typename T>
void RelativeError(const T* q_s, const T* t_s, const T* q_t, const T* t_t,
                   const Eigen::Quaterniond& q_meas, const Eigen::Vector3d& t_meas, T* error) {
  const Eigen::Map<const Eigen::Quaternion<T>> qs(q_s), qt(q_t);
  const Eigen::Map<const Eigen::Matrix<T, 3, 1>> ts(t_s), tt(t_t);
  const Eigen::Quaternion<T> qt_inv = qt.conjugate();
  const Eigen::Quaternion<T> q_pred = qt_inv * qs;
  const Eigen::Matrix<T, 3, 1> t_pred = qt_inv * (ts - tt);
  Eigen::Quaternion<T> q_e = q_pred * q_meas.conjugate().cast<T>();
  if (q_e.w() < T(0)) q_e.coeffs() = -q_e.coeffs();
  const Eigen::Matrix<T, 3, 1> t_e = t_pred - q_e * t_meas.cast<T>();
  error[0] = T(2) * q_e.x();
  error[1] = T(2) * q_e.y();
  error[2] = T(2) * q_e.z();
  error[3] = t_e.x();
  error[4] = t_e.y();
  error[5] = t_e.z();
}

struct RelativePoseCost {
  RelativePoseCost(const PoseGraphEdge& edge) : edge_(edge) {}
  template <typename T>
  bool operator()(const T* q_s, const T* t_s, const T* q_t, const T* t_t, T* residual) const {
    T e[6];
    RelativeError(q_s, t_s, q_t, t_t, edge_.target_from_source.rotation,
                  edge_.target_from_source.translation, e);
    for (int i = 0; i < 6; ++i) {
      residual[i] = T(0);
      for (int j = 0; j < 6; ++j) residual[i] += T(edge_.sqrt_information(i, j)) * e[j];
    }
    return true;
  }
  PoseGraphEdge edge_;
};

// The world's up direction seen in the camera should match the prior's.
struct GravityCost {
  GravityCost(const Eigen::Vector3d& up_in_camera, const Eigen::Vector3d& world_up, double sigma)
      : up_(up_in_camera), world_up_(world_up), weight_(1.0 / sigma) {}
  template <typename T>
  bool operator()(const T* q, T* residual) const {
    const Eigen::Map<const Eigen::Quaternion<T>> world_from_camera(q);
    const Eigen::Matrix<T, 3, 1> up = world_from_camera.conjugate() * world_up_.cast<T>();
    for (int i = 0; i < 3; ++i) residual[i] = T(weight_) * (up[i] - T(up_[i]));
    return true;
  }
  Eigen::Vector3d up_, world_up_;
  double weight_;
};

}  // namespace

Eigen::Matrix<double, 6, 1> EdgeResidual(const PoseGraphEdge& edge,
                                         const Rigid3d& world_from_source,
                                         const Rigid3d& world_from_target) {
  double e[6];
  RelativeError(world_from_source.rotation.coeffs().data(), world_from_source.translation.data(),
                world_from_target.rotation.coeffs().data(), world_from_target.translation.data(),
                edge.target_from_source.rotation, edge.target_from_source.translation, e);
  Eigen::Matrix<double, 6, 1> r;
  for (int i = 0; i < 6; ++i) r[i] = e[i];
  return edge.sqrt_information * r;
}

PoseGraphSummary OptimizePoseGraph(PoseGraph* graph, double cauchy_scale, int max_iterations) {
  SL_CHECK(graph != nullptr);
  const int n = static_cast<int>(graph->world_from_node.size());
  PoseGraphSummary summary;
  summary.edge_chi2.assign(graph->edges.size(), 0.0);
  if (n == 0) return summary;
  SL_CHECK(graph->fixed_node >= 0 && graph->fixed_node < n);
  std::vector<Eigen::Vector4d> q(n);  // x, y, z, w (Eigen's memory order)
  std::vector<Eigen::Vector3d> t(n);
  for (int i = 0; i < n; ++i) {
    q[i] = graph->world_from_node[i].rotation.normalized().coeffs();
    t[i] = graph->world_from_node[i].translation;
  }
  ceres::Problem problem;
  auto* manifold = new ceres::EigenQuaternionManifold();
  ceres::Problem::Options unused;
  (void)unused;
  bool any_edge = false;
  for (const PoseGraphEdge& edge : graph->edges) {
    if (!edge.active) continue;
    SL_CHECK(edge.source >= 0 && edge.source < n && edge.target >= 0 && edge.target < n);
    auto* cost = new ceres::AutoDiffCostFunction<RelativePoseCost, 6, 4, 3, 4, 3>(
        new RelativePoseCost(edge));
    ceres::LossFunction* loss = edge.robust ? new ceres::CauchyLoss(cauchy_scale) : nullptr;
    problem.AddResidualBlock(cost, loss, q[edge.source].data(), t[edge.source].data(),
                             q[edge.target].data(), t[edge.target].data());
    any_edge = true;
  }
  for (int i = 0; i < n && i < static_cast<int>(graph->up_in_camera.size()); ++i) {
    if (!graph->up_in_camera[i]) continue;
    auto* cost = new ceres::AutoDiffCostFunction<GravityCost, 3, 4>(
        new GravityCost(*graph->up_in_camera[i], graph->world_up, graph->gravity_sigma_rad));
    problem.AddResidualBlock(cost, nullptr, q[i].data());
  }
  if (any_edge) {
    bool manifold_owned = false;
    for (int i = 0; i < n; ++i) {
      if (!problem.HasParameterBlock(q[i].data())) continue;
      problem.SetManifold(q[i].data(), manifold);
      manifold_owned = true;
    }
    if (!manifold_owned) delete manifold;
    if (problem.HasParameterBlock(q[graph->fixed_node].data())) {
      problem.SetParameterBlockConstant(q[graph->fixed_node].data());
      problem.SetParameterBlockConstant(t[graph->fixed_node].data());
    }
    ceres::Solver::Options options;
    options.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
    options.max_num_iterations = max_iterations;
    options.num_threads = 2;
    options.logging_type = ceres::SILENT;
    options.minimizer_progress_to_stdout = false;
    ceres::Solver::Summary s;
    ceres::Solve(options, &problem, &s);
    summary.initial_cost = s.initial_cost;
    summary.final_cost = s.final_cost;
    summary.iterations = static_cast<int>(s.iterations.size());
  } else {
    delete manifold;
  }
  for (int i = 0; i < n; ++i) {
    graph->world_from_node[i] =
        Rigid3d(Eigen::Quaterniond(q[i][3], q[i][0], q[i][1], q[i][2]).normalized(), t[i]);
  }
  for (size_t k = 0; k < graph->edges.size(); ++k) {
    const PoseGraphEdge& e = graph->edges[k];
    summary.edge_chi2[k] =
        EdgeResidual(e, graph->world_from_node[e.source], graph->world_from_node[e.target])
            .squaredNorm();
  }
  return summary;
}

}  // namespace scenelabel

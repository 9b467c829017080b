#include "scenelabel/recon/trajectory_metrics.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <map>
#include <optional>

#include "scenelabel/io/poses.h"
#include "scenelabel/io/scene_layout.h"
#include "scenelabel/util/error.h"
#include "scenelabel/util/text.h"

namespace scenelabel {
namespace fs = std::filesystem;

namespace {

Trajectory FromRecords(const std::vector<FrameRecord>& records, const std::string& path) {
  Trajectory t;
  t.path = path;
  for (const auto& r : records) t.poses.push_back({r.timestamp, r.frame, r.world_from_camera});
  return t;
}

Trajectory FromLog(const fs::path& log, const fs::path& frames_csv) {
  const std::vector<Rigid3d> poses = ReadTrajectoryLog(log);
  Trajectory t;
  t.path = log.string();
  std::vector<FrameRecord> records;
  if (fs::exists(frames_csv)) records = ReadFramesCsv(frames_csv);
  const bool with_frames = records.size() == poses.size();
  for (size_t i = 0; i < poses.size(); ++i) {
    TimedPose p;
    p.world_from_camera = poses[i];
    if (with_frames) {
      p.timestamp = records[i].timestamp;
      p.frame = records[i].frame;
    }
    t.poses.push_back(p);
  }
  return t;
}

double Rmse(const std::vector<double>& v) {
  if (v.empty()) return 0.0;
  double s = 0;
  for (double x : v) s += x * x;
  return std::sqrt(s / v.size());
}

}  // namespace

Trajectory ReadTrajectory(const fs::path& path) {
  if (fs::is_directory(path)) {
    const SceneLayout layout(path);
    const fs::path log = layout.TrajectoryLog();
    if (!fs::exists(log))
      throw InputError(log.string(), "", "file not found (run `scenelabel integrate` first)");
    return FromLog(log, layout.FramesCsv());
  }
  if (!fs::exists(path)) throw InputError(path.string(), "", "file not found");
  const std::string ext = path.extension().string();
  if (ext == ".log") {
    return FromLog(path, SceneLayout(path.parent_path().parent_path()).FramesCsv());
  }
  if (ext == ".csv") return FromRecords(ReadFramesCsv(path), path.string());
  Trajectory t;
  t.path = path.string();
  for (const StampedPose& s : ReadTumTrajectory(path)) {
    TimedPose p;
    p.timestamp = s.timestamp;
    p.world_from_camera = s.world_from_camera;
    t.poses.push_back(p);
  }
  return t;
}

namespace {

using PosePairs = std::vector<std::pair<const TimedPose*, const TimedPose*>>;  // (estimated, truth)

bool AllHave(const Trajectory& t, auto field) {
  return !t.poses.empty() && std::all_of(t.poses.begin(), t.poses.end(), [&](const TimedPose& p) {
    return (p.*field).has_value();
  });
}

PosePairs PairsByFrame(const Trajectory& estimated, const Trajectory& truth) {
  PosePairs pairs;
  std::map<int, const TimedPose*> by_frame;
  for (const auto& p : truth.poses) by_frame[*p.frame] = &p;
  for (const auto& p : estimated.poses) {
    const auto it = by_frame.find(*p.frame);
    if (it != by_frame.end()) pairs.emplace_back(&p, it->second);
  }
  return pairs;
}

PosePairs PairsByTimestamp(const Trajectory& estimated, const Trajectory& truth,
                           double max_time_difference) {
  PosePairs pairs;
  std::vector<const TimedPose*> sorted;
  for (const auto& p : truth.poses) sorted.push_back(&p);
  std::sort(sorted.begin(), sorted.end(),
            [](auto* a, auto* b) { return *a->timestamp < *b->timestamp; });
  for (const auto& p : estimated.poses) {
    const double t = *p.timestamp;
    auto it = std::lower_bound(sorted.begin(), sorted.end(), t,
                               [](const TimedPose* q, double v) { return *q->timestamp < v; });
    const TimedPose* best = nullptr;
    for (auto c : {it, it == sorted.begin() ? it : it - 1}) {
      if (c == sorted.end()) continue;
      if (!best || std::abs(*(*c)->timestamp - t) < std::abs(*best->timestamp - t)) best = *c;
    }
    if (best && std::abs(*best->timestamp - t) <= max_time_difference) pairs.emplace_back(&p, best);
  }
  return pairs;
}

// Matches estimated to true poses by frame number, else by timestamp, else by index; sets
// `m->association` and `m->matched`.
PosePairs AssociatePoses(const Trajectory& estimated, const Trajectory& truth,
                         const TrajectoryEvalOptions& options, TrajectoryMetrics* m) {
  PosePairs pairs;
  if (AllHave(estimated, &TimedPose::frame) && AllHave(truth, &TimedPose::frame)) {
    m->association = "frame";
    pairs = PairsByFrame(estimated, truth);
  } else if (AllHave(estimated, &TimedPose::timestamp) && AllHave(truth, &TimedPose::timestamp)) {
    m->association = "timestamp";
    pairs = PairsByTimestamp(estimated, truth, options.max_time_difference);
  } else {
    m->association = "index";
    if (estimated.poses.size() != truth.poses.size()) {
      throw InputError(estimated.path, "",
                       "has no frame numbers or timestamps to match against " + truth.path +
                           ", and the pose counts differ (" +
                           std::to_string(estimated.poses.size()) + " vs " +
                           std::to_string(truth.poses.size()) + ")");
    }
    for (size_t i = 0; i < truth.poses.size(); ++i)
      pairs.emplace_back(&estimated.poses[i], &truth.poses[i]);
  }
  if (pairs.size() < 2) {
    throw InputError(estimated.path, "",
                     "expected at least 2 poses matching " + truth.path + " by " + m->association +
                         ", found " + std::to_string(pairs.size()));
  }
  m->matched = static_cast<int>(pairs.size());
  return pairs;
}

// ATE as given, after the best rigid fit and after the best similarity fit.
void AbsoluteErrors(const Eigen::Matrix3Xd& est, const Eigen::Matrix3Xd& gt, TrajectoryMetrics* m) {
  const int n = static_cast<int>(est.cols());
  std::vector<double> errors(n);
  for (int i = 0; i < n; ++i) errors[i] = (est.col(i) - gt.col(i)).norm();
  m->ate_rmse_m = Rmse(errors);
  m->ate_max_m = *std::max_element(errors.begin(), errors.end());
  double sum = 0;
  for (double e : errors) sum += e;
  m->ate_mean_m = sum / n;
  auto fitted_rmse = [&](bool scaling, double* scale) {
    const Eigen::Matrix4d T = Eigen::umeyama(est, gt, scaling);
    if (scale) *scale = T.topLeftCorner<3, 3>().col(0).norm();
    std::vector<double> e(n);
    for (int i = 0; i < n; ++i)
      e[i] = (T.topLeftCorner<3, 3>() * est.col(i) + T.topRightCorner<3, 1>() - gt.col(i)).norm();
    return Rmse(e);
  };
  m->ate_rigid_rmse_m = fitted_rmse(false, nullptr);
  m->ate_sim_rmse_m = fitted_rmse(true, &m->sim_scale);
}

// RMSE of the relative pose error over segments from each pair i to the first j whose `along`
// (path length or time) reaches `segment`: translation and rotation (degrees) per unit of
// `along`. Empty when no segment is long enough.
std::optional<std::pair<double, double>> RelativeErrors(const PosePairs& pairs,
                                                        const std::vector<double>& along,
                                                        double segment) {
  const int n = static_cast<int>(pairs.size());
  std::vector<double> t_err, r_err;
  int j = 0;
  for (int i = 0; i < n; ++i) {
    j = std::max(j, i + 1);
    while (j < n && along[j] - along[i] < segment) ++j;
    if (j >= n) break;
    const double len = along[j] - along[i];
    if (len <= 0) continue;
    const Rigid3d d_gt =
        pairs[i].second->world_from_camera.Inverse() * pairs[j].second->world_from_camera;
    const Rigid3d d_est =
        pairs[i].first->world_from_camera.Inverse() * pairs[j].first->world_from_camera;
    const Rigid3d e = d_gt.Inverse() * d_est;
    t_err.push_back(e.translation.norm() / len);
    r_err.push_back(RotationAngle(e.rotation, Eigen::Quaterniond::Identity()) * 180.0 / M_PI / len);
  }
  if (t_err.empty()) return std::nullopt;
  return std::make_pair(Rmse(t_err), Rmse(r_err));
}

}  // namespace

void TrajectoryEvalOptions::Validate() const {
  if (!(max_time_difference >= 0 && max_time_difference <= 10))
    throw OptionError("max_time_difference", "seconds in 0..10");
  if (!(rpe_distance_m > 0 && rpe_distance_m <= 1000))
    throw OptionError("rpe_distance_m", "metres in (0, 1000]");
  if (!(rpe_seconds > 0 && rpe_seconds <= 3600))
    throw OptionError("rpe_seconds", "seconds in (0, 3600]");
}

TrajectoryMetrics EvaluateTrajectory(const Trajectory& estimated, const Trajectory& truth,
                                     const TrajectoryEvalOptions& options) {
  options.Validate();
  TrajectoryMetrics m;
  const PosePairs pairs = AssociatePoses(estimated, truth, options, &m);
  const int n = m.matched;
  Eigen::Matrix3Xd est(3, n), gt(3, n);
  for (int i = 0; i < n; ++i) {
    est.col(i) = pairs[i].first->world_from_camera.translation;
    gt.col(i) = pairs[i].second->world_from_camera.translation;
  }
  AbsoluteErrors(est, gt, &m);

  // RPE over segments of the ground truth's path length or duration.
  std::vector<double> along(n, 0.0);
  for (int i = 1; i < n; ++i) along[i] = along[i - 1] + (gt.col(i) - gt.col(i - 1)).norm();
  m.path_length_m = along.back();
  if (const auto rpe = RelativeErrors(pairs, along, options.rpe_distance_m)) {
    m.rpe_trans_per_m = rpe->first;
    m.rpe_rot_deg_per_m = rpe->second;
  }
  const bool timed = std::all_of(pairs.begin(), pairs.end(),
                                 [](const auto& p) { return p.second->timestamp.has_value(); });
  if (timed) {
    std::vector<double> seconds(n);
    for (int i = 0; i < n; ++i) seconds[i] = *pairs[i].second->timestamp;
    if (const auto rpe = RelativeErrors(pairs, seconds, options.rpe_seconds)) {
      m.rpe_trans_m_per_s = rpe->first;
      m.rpe_rot_deg_per_s = rpe->second;
    }
  }
  return m;
}

}  // namespace scenelabel

#include "scenelabel/recon/mapping.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <numeric>
#include <optional>

#include "scenelabel/recon/features.h"
#include "scenelabel/recon/pose_graph.h"
#include "scenelabel/util/error.h"
#include "scenelabel/util/log.h"
#include "scenelabel/util/progress.h"

namespace scenelabel {

const char* PoseModeName(PoseMode mode) {
  switch (mode) {
    case PoseMode::kAuto:
      return "auto";
    case PoseMode::kKeep:
      return "keep";
    case PoseMode::kRefine:
      return "refine";
    case PoseMode::kSlam:
      return "slam";
  }
  return "?";
}

PoseMode ParsePoseMode(const std::string& name) {
  if (name == "auto") return PoseMode::kAuto;
  if (name == "keep") return PoseMode::kKeep;
  if (name == "refine") return PoseMode::kRefine;
  if (name == "slam") return PoseMode::kSlam;
  throw InputError("--poses", "", "expected auto, keep, refine or slam, got '" + name + "'");
}

namespace {

using Clock = std::chrono::steady_clock;
double Since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

constexpr double kDeg = M_PI / 180.0;

double ValidFraction(const cv::Mat& depth) {
  return depth.empty() ? 0.0 : double(cv::countNonZero(depth > 0)) / double(depth.total());
}

// Slerp/lerp between two transforms.
Rigid3d Interpolate(const Rigid3d& a, const Rigid3d& b, double s) {
  return Rigid3d(a.rotation.slerp(s, b.rotation), (1 - s) * a.translation + s * b.translation);
}

struct PairJob {
  int a = 0, b = 0;  // keyframe numbers; source a, target b
  std::string kind;
  Rigid3d init;  // target_from_source guess
  RegistrationResult result;
  bool accepted = false;
  std::string reason;
};

}  // namespace

MappingResult EstimatePoses(const SceneFrames& frames, const MappingOptions& options) {
  const int n = frames.size();
  MappingResult out;
  out.world_from_camera.resize(n);
  out.dropped_reason.assign(n, "");
  for (int i = 0; i < n; ++i) out.world_from_camera[i] = frames.records()[i].world_from_camera;

  PoseMode mode = options.mode;
  const PoseSource source = frames.info().pose_source;
  if (mode == PoseMode::kAuto) {
    mode = source == PoseSource::kOdometry ? PoseMode::kRefine
           : source == PoseSource::kNone   ? PoseMode::kSlam
                                           : PoseMode::kKeep;
  }
  if (mode == PoseMode::kRefine && source == PoseSource::kNone) {
    throw InputError(frames.layout().FramesCsv().string(), "",
                     "--poses refine needs poses in frames.csv, but the scene was imported "
                     "without them (use --poses slam)");
  }
  out.mode = mode;
  const bool color_registered = frames.info().extra.value("depth_color_registered", true);
  const bool hybrid = frames.has_color() && !options.geometric_only && color_registered;
  out.method = hybrid ? RegistrationMethod::kHybrid : RegistrationMethod::kGeometric;
  if (mode == PoseMode::kKeep) return out;

  RegistrationOptions reg = options.registration;
  reg.method = out.method;
  const std::vector<FrameRecord>& records = frames.records();
  auto motion_exceeds = [&](const Rigid3d& a, const Rigid3d& b) {
    return (a.translation - b.translation).norm() > options.keyframe_translation_m ||
           RotationAngle(a.rotation, b.rotation) > options.keyframe_rotation_deg * kDeg;
  };

  // Keyframe number -> frame position, their working frames and prepared registration frames.
  std::vector<int> kf;
  std::vector<RgbdFrame> kf_frames;
  std::vector<std::unique_ptr<RegistrationFrame>> kf_reg;
  // For tracked (slam) mode: each frame's keyframe and pose relative to it.
  std::vector<int> anchor(n, -1);
  std::vector<Rigid3d> anchor_from_frame(n);
  std::vector<Rigid3d> prior = out.world_from_camera;  // the graph's initial keyframe poses
  std::vector<PairJob> jobs;

  auto t_load = Clock::now();
  if (mode == PoseMode::kRefine) {
    // Keyframes by the odometry's motion.
    int last = -1;
    std::vector<int> picked;
    for (int i = 0; i < n; ++i) {
      if (last < 0 || i - last >= options.keyframe_max_gap ||
          motion_exceeds(records[last].world_from_camera, records[i].world_from_camera)) {
        picked.push_back(i);
        last = i;
      }
    }
    std::vector<RgbdFrame> loaded(picked.size());
    Progress progress("load keyframes", static_cast<long long>(picked.size()));
    tbb::parallel_for(size_t{0}, picked.size(), [&](size_t k) {
      loaded[k] = frames.LoadWorking(picked[k], hybrid);
      progress.Advance();
    });
    progress.Finish();
    for (size_t k = 0; k < picked.size(); ++k) {
      if (ValidFraction(loaded[k].depth) < 0.05) {
        out.dropped_reason[picked[k]] = "too little valid depth";
        continue;
      }
      kf.push_back(picked[k]);
      kf_frames.push_back(std::move(loaded[k]));
    }
    out.seconds_load = Since(t_load);
    kf_reg.resize(kf.size());
    tbb::parallel_for(size_t{0}, kf.size(), [&](size_t k) {
      kf_reg[k] = std::make_unique<RegistrationFrame>(kf_frames[k], reg);
    });
    for (size_t k = 1; k < kf.size(); ++k) {
      PairJob job;
      job.a = static_cast<int>(k - 1);
      job.b = static_cast<int>(k);
      job.kind = "sequential";
      job.init = records[kf[k]].world_from_camera.Inverse() * records[kf[k - 1]].world_from_camera;
      jobs.push_back(job);
    }
  } else {
    // Tracking: every frame against the current keyframe. Frames are loaded in parallel a chunk
    // at a time and released once tracked (keyframes keep theirs), so memory stays bounded.
    constexpr int kChunk = 64;
    std::vector<RgbdFrame> loaded(n);
    const auto t_track = Clock::now();
    Progress progress("track", n);
    Rigid3d kf_from_previous;
    int lost_in_a_row = 0;
    for (int i = 0; i < n; ++i, progress.Advance()) {
      if (i % kChunk == 0) {
        const auto t_chunk = Clock::now();
        tbb::parallel_for(i, std::min(n, i + kChunk),
                          [&](int j) { loaded[j] = frames.LoadWorking(j, hybrid); });
        out.seconds_load += Since(t_chunk);
      }
      struct Release {
        RgbdFrame& frame;
        ~Release() { frame = RgbdFrame(); }
      } release{loaded[i]};
      if (ValidFraction(loaded[i].depth) < 0.05) {
        out.dropped_reason[i] = "too little valid depth";
        continue;
      }
      auto frame = std::make_unique<RegistrationFrame>(loaded[i], reg);
      if (kf.empty()) {
        kf.push_back(i);
        kf_frames.push_back(loaded[i]);
        anchor[i] = 0;
        kf_reg.push_back(std::move(frame));
        continue;
      }
      const int k = static_cast<int>(kf.size()) - 1;
      RegistrationResult r = Register(*frame, *kf_reg[k], kf_from_previous, reg);
      bool ok = r.converged && r.stats.fitness >= options.min_fitness &&
                r.stats.overlap >= options.min_overlap && r.stats.rmse <= options.max_rmse_m;
      if (!ok) {
        r = Register(*frame, *kf_reg[k], Rigid3d(), reg);
        ok = r.converged && r.stats.fitness >= options.min_fitness &&
             r.stats.overlap >= options.min_overlap && r.stats.rmse <= options.max_rmse_m;
      }
      if (!ok) {
        out.dropped_reason[i] = "tracking failed";
        if (++lost_in_a_row >= 5) {
          // Start over from this frame as a new keyframe placed at the last known pose; the pose
          // graph's loop closures may reconnect it.
          kf.push_back(i);
          kf_frames.push_back(loaded[i]);
          kf_reg.push_back(std::move(frame));
          prior[i] = prior[kf[k]] * kf_from_previous;
          anchor[i] = static_cast<int>(kf.size()) - 1;
          out.dropped_reason[i].clear();
          kf_from_previous = Rigid3d();
          lost_in_a_row = 0;
          LogWarning("tracking lost at frame " + frames.stem(i) + "; restarted there");
        }
        continue;
      }
      lost_in_a_row = 0;
      const Rigid3d kf_from_frame = r.target_from_source;
      const bool new_kf = kf_from_frame.translation.norm() > options.keyframe_translation_m ||
                          RotationAngle(kf_from_frame.rotation, Eigen::Quaterniond::Identity()) >
                              options.keyframe_rotation_deg * kDeg ||
                          r.stats.overlap < 0.6 || i - kf[k] >= options.keyframe_max_gap;
      if (new_kf) {
        kf.push_back(i);
        kf_frames.push_back(loaded[i]);
        kf_reg.push_back(std::move(frame));
        prior[i] = prior[kf[k]] * kf_from_frame;
        anchor[i] = static_cast<int>(kf.size()) - 1;
        PairJob job;
        job.a = k;
        job.b = k + 1;
        job.kind = "sequential";
        job.init = kf_from_frame.Inverse();
        // Registered already (as frame -> keyframe); store it in the a -> b direction.
        job.result = r;
        job.result.target_from_source = kf_from_frame.Inverse();
        // Open3D's information is in the target frame of its own estimate (the old keyframe);
        // the edge's target is the new keyframe: rotate the information into it.
        Matrix6d adjoint = Matrix6d::Zero();
        const Eigen::Matrix3d Rn = kf_from_frame.rotation.toRotationMatrix().transpose();
        adjoint.topLeftCorner<3, 3>() = Rn;
        adjoint.bottomRightCorner<3, 3>() = Rn;
        job.result.information = adjoint * r.information * adjoint.transpose();
        job.accepted = true;
        jobs.push_back(job);
        kf_from_previous = Rigid3d();
      } else {
        anchor[i] = k;
        anchor_from_frame[i] = kf_from_frame;
        prior[i] = prior[kf[k]] * kf_from_frame;
        kf_from_previous = kf_from_frame;
      }
    }
    progress.Finish();
    out.seconds_tracking = Since(t_track) - out.seconds_load;
  }
  const int num_kf = static_cast<int>(kf.size());
  out.keyframes = kf;
  if (num_kf == 0) {
    throw InputError(frames.layout().DepthDir().string(), "",
                     "expected frames with valid depth, found none usable");
  }

  // Loop closure candidates: earlier keyframes that the prior says overlap this one.
  const auto t_reg = Clock::now();
  if (options.loop_closure && num_kf > 2) {
    for (int b = 2; b < num_kf; ++b) {
      std::vector<std::pair<int, double>> scored;
      for (int a = 0; a + 1 < b; ++a) {
        const Rigid3d guess = prior[kf[b]].Inverse() * prior[kf[a]];
        const AlignmentStats s = MeasureAlignment(kf_frames[a], kf_frames[b], guess, 0.1, 8);
        if (s.overlap * s.fitness >= options.min_candidate_overlap)
          scored.emplace_back(a, s.overlap);
      }
      // Prefer the oldest (the longest loops), spread apart.
      std::vector<int> chosen;
      for (const auto& [a, score] : scored) {
        if (static_cast<int>(chosen.size()) >= options.loop_candidates_per_keyframe) break;
        if (a == b - 1) continue;
        bool near = false;
        for (int c : chosen) near = near || std::abs(c - a) < 3;
        if (near) continue;
        chosen.push_back(a);
        PairJob job;
        job.a = a;
        job.b = b;
        job.kind = "proximity";
        job.init = prior[kf[b]].Inverse() * prior[kf[a]];
        jobs.push_back(job);
      }
    }
  }
  std::vector<std::optional<Features>> features(num_kf);
  const bool can_use_features = options.use_features && hybrid;
  if (can_use_features) {
    tbb::parallel_for(0, num_kf, [&](int k) { features[k] = ComputeFeatures(kf_frames[k]); });
  }
  // Appearance candidates when tracking from scratch: keyframes the tracked poses do not bring
  // together (they may have drifted) but whose ORB features match; their initial guess comes
  // from PnP on the matches. (Device odometry drifts too little for this to add loops.)
  if (options.loop_closure && can_use_features && mode == PoseMode::kSlam && num_kf > 3) {
    std::vector<std::vector<char>> paired(num_kf, std::vector<char>(num_kf, 0));
    for (const PairJob& job : jobs) paired[job.a][job.b] = 1;
    std::vector<std::pair<int, int>> pairs;
    for (int b = 3; b < num_kf; ++b)
      for (int a = 0; a + 3 <= b; ++a)
        if (!paired[a][b]) pairs.emplace_back(a, b);
    std::vector<std::optional<Rigid3d>> guess(pairs.size());
    std::vector<int> matches(pairs.size(), 0);
    tbb::parallel_for(size_t{0}, pairs.size(), [&](size_t p) {
      const auto [a, b] = pairs[p];
      guess[p] = FeaturePose(*features[a], *features[b], kf_frames[b].camera, &matches[p]);
    });
    std::vector<int> per_kf(num_kf, 0);
    std::vector<size_t> order(pairs.size());
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(),
              [&](size_t x, size_t y) { return matches[x] > matches[y]; });
    for (size_t p : order) {
      const auto [a, b] = pairs[p];
      if (!guess[p] || matches[p] < options.min_appearance_matches) continue;
      if (per_kf[b] >= 2) continue;
      ++per_kf[b];
      PairJob job;
      job.a = a;
      job.b = b;
      job.kind = "appearance";
      job.init = *guess[p];
      jobs.push_back(job);
    }
  }
  // Register all pairs that still need it, in parallel.
  auto gate = [&](PairJob& job) {
    const RegistrationResult& r = job.result;
    if (!r.converged) return std::string("did not converge");
    if (r.stats.overlap < options.min_overlap) return std::string("too little overlap");
    if (r.stats.fitness < options.min_fitness) return std::string("low fitness");
    if (r.stats.rmse > options.max_rmse_m) return std::string("high rmse");
    // Checked against the prior poses (for appearance pairs too: their PnP guess only seeds it).
    const Rigid3d prior_rel = prior[kf[job.b]].Inverse() * prior[kf[job.a]];
    const Rigid3d dev = prior_rel.Inverse() * r.target_from_source;
    const double dist = (prior[kf[job.a]].translation - prior[kf[job.b]].translation).norm();
    const double t_gate = mode == PoseMode::kRefine ? 0.04 + 0.04 * dist : 0.3 + 0.1 * dist;
    const double r_gate = (mode == PoseMode::kRefine ? 3.0 + 2.0 * dist : 15.0) * kDeg;
    if (dev.translation.norm() > t_gate ||
        RotationAngle(dev.rotation, Eigen::Quaterniond::Identity()) > r_gate)
      return std::string("disagrees with the prior");
    return std::string();
  };
  {
    Progress progress("register", static_cast<long long>(jobs.size()), "pairs");
    tbb::parallel_for(size_t{0}, jobs.size(), [&](size_t j) {
      PairJob& job = jobs[j];
      if (job.accepted) {
        progress.Advance();
        return;
      }
      job.result = Register(*kf_reg[job.a], *kf_reg[job.b], job.init, reg);
      job.reason = gate(job);
      if (!job.reason.empty() && can_use_features) {
        int matches = 0;
        const auto guess =
            FeaturePose(*features[job.a], *features[job.b], kf_frames[job.b].camera, &matches);
        if (guess) {
          PairJob retry = job;
          retry.result = Register(*kf_reg[job.a], *kf_reg[job.b], *guess, reg);
          retry.reason = gate(retry);
          if (retry.reason.empty()) {
            job = retry;
            job.kind += "+features";
          }
        }
      }
      job.accepted = job.reason.empty();
      progress.Advance();
    });
  }
  out.seconds_registration = Since(t_reg);

  // One pose graph over the keyframes.
  const auto t_graph = Clock::now();
  PoseGraph graph;
  for (int k = 0; k < num_kf; ++k) graph.world_from_node.push_back(prior[kf[k]]);
  graph.fixed_node = 0;
  std::vector<int> edge_of_job(jobs.size(), -1);
  if (mode == PoseMode::kRefine) {
    for (int k = 1; k < num_kf; ++k) {
      PoseGraphEdge e;
      e.source = k - 1;
      e.target = k;
      e.target_from_source = prior[kf[k]].Inverse() * prior[kf[k - 1]];
      const double d = e.target_from_source.translation.norm();
      e.sqrt_information = SqrtInformationFromSigmas(
          (options.odometry_sigma_deg + options.odometry_sigma_deg_per_m * d) * kDeg,
          options.odometry_sigma_m + options.odometry_sigma_per_m * d);
      graph.edges.push_back(e);
    }
    if (frames.info().gravity_aligned) {
      graph.gravity_sigma_rad = options.gravity_sigma_deg * kDeg;
      for (int k = 0; k < num_kf; ++k)
        graph.up_in_camera.push_back(prior[kf[k]].rotation.conjugate() * graph.world_up);
    }
  }
  for (size_t j = 0; j < jobs.size(); ++j) {
    if (!jobs[j].accepted) continue;
    PoseGraphEdge e;
    e.source = jobs[j].a;
    e.target = jobs[j].b;
    e.target_from_source = jobs[j].result.target_from_source;
    e.sqrt_information =
        SqrtInformationFromRegistration(jobs[j].result.information, options.registration_sigma_m);
    // In tracking mode the sequential edges are the backbone; everything else may be wrong.
    e.robust = !(mode == PoseMode::kSlam && jobs[j].kind == "sequential");
    edge_of_job[j] = static_cast<int>(graph.edges.size());
    graph.edges.push_back(e);
  }
  PoseGraphSummary summary = OptimizePoseGraph(&graph);
  // Drop robust edges the solution does not support, then solve again.
  constexpr double kChi2Gate = 40.0;
  bool pruned = false;
  for (size_t j = 0; j < jobs.size(); ++j) {
    const int e = edge_of_job[j];
    if (e < 0 || !graph.edges[e].robust) continue;
    if (summary.edge_chi2[e] > kChi2Gate) {
      graph.edges[e].active = false;
      jobs[j].accepted = false;
      jobs[j].reason = "inconsistent with the pose graph";
      pruned = true;
    }
  }
  if (pruned) {
    for (int k = 0; k < num_kf; ++k) graph.world_from_node[k] = prior[kf[k]];
    summary = OptimizePoseGraph(&graph);
  }
  out.seconds_graph = Since(t_graph);

  for (size_t j = 0; j < jobs.size(); ++j) {
    MappingEdge e;
    e.source_frame = kf[jobs[j].a];
    e.target_frame = kf[jobs[j].b];
    e.kind = jobs[j].kind;
    e.accepted = jobs[j].accepted;
    e.reason = jobs[j].reason;
    e.fitness = jobs[j].result.stats.fitness;
    e.overlap = jobs[j].result.stats.overlap;
    e.rmse = jobs[j].result.stats.rmse;
    e.chi2 = edge_of_job[j] >= 0 ? summary.edge_chi2[edge_of_job[j]] : 0.0;
    if (e.kind != "sequential") (e.accepted ? out.loops_accepted : out.loops_rejected)++;
    out.edges.push_back(e);
  }

  // Place every frame.
  std::vector<Rigid3d> refined_kf = graph.world_from_node;
  if (mode == PoseMode::kRefine) {
    // Non-keyframes: their odometry, corrected by the interpolated keyframe corrections.
    std::vector<Rigid3d> correction(num_kf);
    for (int k = 0; k < num_kf; ++k) correction[k] = refined_kf[k] * prior[kf[k]].Inverse();
    int k = 0;
    for (int i = 0; i < n; ++i) {
      while (k + 1 < num_kf && kf[k + 1] <= i) ++k;
      Rigid3d c = correction[k];
      if (i > kf[k] && k + 1 < num_kf) {
        const double s = double(i - kf[k]) / double(kf[k + 1] - kf[k]);
        c = Interpolate(correction[k], correction[k + 1], s);
      } else if (i < kf[0]) {
        c = correction[0];
      }
      out.world_from_camera[i] = c * records[i].world_from_camera;
    }
  } else {
    for (int i = 0; i < n; ++i) {
      if (anchor[i] >= 0) {
        out.world_from_camera[i] = anchor[i] < num_kf && kf[anchor[i]] == i
                                       ? refined_kf[anchor[i]]
                                       : refined_kf[anchor[i]] * anchor_from_frame[i];
      }
    }
    // Frames that could not be tracked: the pose of the nearest tracked frame before them.
    int last_good = -1;
    for (int i = 0; i < n; ++i) {
      if (anchor[i] >= 0)
        last_good = i;
      else if (last_good >= 0)
        out.world_from_camera[i] = out.world_from_camera[last_good];
    }
  }
  for (int i = 0; i < n; ++i) {
    out.max_correction_m = std::max(
        out.max_correction_m,
        (out.world_from_camera[i].translation - records[i].world_from_camera.translation).norm());
  }
  out.keyframe_frames = std::move(kf_frames);
  return out;
}

}  // namespace scenelabel

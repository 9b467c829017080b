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
  throw OptionError("mode", "auto, keep, refine or slam, got '" + name + "'");
}

void MappingOptions::Validate() const {
  auto positive = [](double v) { return v > 0 && std::isfinite(v); };
  if (!positive(keyframe_translation_m)) throw OptionError("keyframe_translation_m", "metres > 0");
  if (!(keyframe_rotation_deg > 0 && keyframe_rotation_deg <= 180))
    throw OptionError("keyframe_rotation_deg", "degrees in (0, 180]");
  if (keyframe_max_gap < 1) throw OptionError("keyframe_max_gap", "frames >= 1");
  if (loop_candidates_per_keyframe < 0)
    throw OptionError("loop_candidates_per_keyframe", "an integer >= 0");
  if (min_appearance_matches < 6) throw OptionError("min_appearance_matches", "an integer >= 6");
  for (const auto& [name, value] : {std::pair{"min_candidate_overlap", min_candidate_overlap},
                                    {"min_fitness", min_fitness},
                                    {"min_overlap", min_overlap}}) {
    if (!(value >= 0 && value <= 1)) throw OptionError(name, "a fraction in 0..1");
  }
  if (!(loop_max_rotation_deg > 0 && loop_max_rotation_deg <= 180))
    throw OptionError("loop_max_rotation_deg", "degrees in (0, 180]");
  if (wide_loops_per_keyframe < 0) throw OptionError("wide_loops_per_keyframe", "an integer >= 0");
  for (const auto& [name, value] : {std::pair{"max_rmse_m", max_rmse_m},
                                    {"registration_sigma_m", registration_sigma_m},
                                    {"refine_registration_sigma_m", refine_registration_sigma_m},
                                    {"wide_loop_gate_m", wide_loop_gate_m},
                                    {"odometry_sigma_m", odometry_sigma_m},
                                    {"odometry_sigma_deg", odometry_sigma_deg},
                                    {"gravity_sigma_deg", gravity_sigma_deg}}) {
    if (!positive(value)) throw OptionError(name, "a number > 0");
  }
  if (!(odometry_sigma_per_m >= 0 && std::isfinite(odometry_sigma_per_m)))
    throw OptionError("odometry_sigma_per_m", "a number >= 0");
  if (!(odometry_sigma_deg_per_m >= 0 && std::isfinite(odometry_sigma_deg_per_m)))
    throw OptionError("odometry_sigma_deg_per_m", "a number >= 0");
  if (!(odometry_jump_m >= 0 && std::isfinite(odometry_jump_m)))
    throw OptionError("odometry_jump_m", "metres >= 0 (0 = off)");
  ValidateNested("registration", [this] { registration.Validate(); });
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
  bool wide = false;  // a loop between views turned further apart than loop_max_rotation_deg
  std::string reason;
};

// EstimatePoses as its steps, after COLMAP's IncrementalMapper: keyframes (from the odometry, or
// by tracking), loop candidates (proximity, appearance), registration of every pair, one pose
// graph solved and pruned, every frame placed.
class Mapper {
 public:
  Mapper(const SceneFrames& frames, const MappingOptions& options)
      : frames_(frames), options_(options), records_(frames.records()), n_(frames.size()) {}

  MappingResult Run() {
    InitialPoses();
    if (!ChooseMode()) return std::move(out_);
    if (mode_ == PoseMode::kRefine) {
      PickOdometryKeyframes();
    } else {
      TrackFrames();
    }
    out_.keyframes = kf_;
    if (kf_.empty()) {
      throw InputError(frames_.layout().DepthDir().string(), "",
                       "expected frames with valid depth, found none usable");
    }
    const auto t_reg = Clock::now();
    AddProximityCandidates();
    ComputeKeyframeFeatures();
    AddAppearanceCandidates();
    RegisterPairs();
    out_.seconds_registration = Since(t_reg);
    const auto t_graph = Clock::now();
    BuildPoseGraph();
    SolveAndPrune();
    AddVerifiedWideLoops();
    out_.seconds_graph = Since(t_graph);
    ReportEdges();
    PlaceFrames();
    out_.keyframe_frames = std::move(kf_frames_);
    return std::move(out_);
  }

 private:
  int NumKeyframes() const { return static_cast<int>(kf_.size()); }

  void InitialPoses() {
    out_.world_from_camera.resize(n_);
    out_.dropped_reason.assign(n_, "");
    for (int i = 0; i < n_; ++i) out_.world_from_camera[i] = records_[i].world_from_camera;
    prior_ = out_.world_from_camera;
    FindJumps();
    anchor_.assign(n_, -1);
    anchor_from_frame_.resize(n_);
  }

  void FindJumps() {
    if (options_.odometry_jump_m <= 0 || frames_.info().pose_source != PoseSource::kOdometry) {
      jump_.assign(std::max(0, n_ - 1), 0.0);
      return;
    }
    std::vector<Rigid3d> odometry(n_);
    std::vector<double> timestamps(n_);
    for (int i = 0; i < n_; ++i) {
      odometry[i] = records_[i].world_from_camera;
      timestamps[i] = records_[i].timestamp;
    }
    jump_ = FindOdometryJumps(odometry, timestamps, options_.odometry_jump_m);
  }

  // The jumps in the odometry from frame a to frame b (a < b), summed.
  double JumpsBetween(int a, int b) const {
    double sum = 0.0;
    for (int i = a; i < b; ++i) sum += jump_[i];
    return sum;
  }

  // Auto: refine device odometry, track when the scene has no poses, keep ground truth. Returns
  // false when the poses are kept as they are.
  bool ChooseMode() {
    mode_ = options_.mode;
    const PoseSource source = frames_.info().pose_source;
    if (mode_ == PoseMode::kAuto) {
      mode_ = source == PoseSource::kOdometry ? PoseMode::kRefine
              : source == PoseSource::kNone   ? PoseMode::kSlam
                                              : PoseMode::kKeep;
    }
    if (mode_ == PoseMode::kRefine && source == PoseSource::kNone) {
      throw InputError(frames_.layout().FramesCsv().string(), "",
                       "--poses refine needs poses in frames.csv, but the scene was imported "
                       "without them (use --poses slam)");
    }
    out_.mode = mode_;
    const bool color_registered = frames_.info().extra.value("depth_color_registered", true);
    hybrid_ = frames_.has_color() && !options_.geometric_only && color_registered;
    out_.method = hybrid_ ? RegistrationMethod::kHybrid : RegistrationMethod::kGeometric;
    reg_ = options_.registration;
    reg_.method = out_.method;
    can_use_features_ = options_.use_features && hybrid_;
    return mode_ != PoseMode::kKeep;
  }

  bool MotionExceeds(const Rigid3d& a, const Rigid3d& b) const {
    return (a.translation - b.translation).norm() > options_.keyframe_translation_m ||
           RotationAngle(a.rotation, b.rotation) > options_.keyframe_rotation_deg * kDeg;
  }

  bool Acceptable(const RegistrationResult& r) const {
    return r.converged && r.stats.fitness >= options_.min_fitness &&
           r.stats.overlap >= options_.min_overlap && r.stats.rmse <= options_.max_rmse_m;
  }

  void AddKeyframe(int i, const RgbdFrame& frame, std::unique_ptr<RegistrationFrame> reg_frame) {
    kf_.push_back(i);
    kf_frames_.push_back(frame);
    kf_reg_.push_back(std::move(reg_frame));
  }

  // Refine: keyframes every keyframe_translation_m / keyframe_rotation_deg of odometry motion
  // (and at most keyframe_max_gap apart), loaded in parallel, each registered to the previous.
  void PickOdometryKeyframes() {
    const auto t_load = Clock::now();
    int last = -1;
    std::vector<int> picked;
    for (int i = 0; i < n_; ++i) {
      if (last < 0 || i - last >= options_.keyframe_max_gap ||
          MotionExceeds(records_[last].world_from_camera, records_[i].world_from_camera)) {
        picked.push_back(i);
        last = i;
      }
    }
    std::vector<RgbdFrame> loaded(picked.size());
    Progress progress("load keyframes", static_cast<long long>(picked.size()));
    tbb::parallel_for(size_t{0}, picked.size(), [&](size_t k) {
      loaded[k] = frames_.LoadWorking(picked[k], hybrid_);
      progress.Advance();
    });
    progress.Finish();
    for (size_t k = 0; k < picked.size(); ++k) {
      if (ValidFraction(loaded[k].depth) < 0.05) {
        out_.dropped_reason[picked[k]] = "too little valid depth";
        continue;
      }
      kf_.push_back(picked[k]);
      kf_frames_.push_back(std::move(loaded[k]));
    }
    out_.seconds_load = Since(t_load);
    kf_reg_.resize(kf_.size());
    tbb::parallel_for(size_t{0}, kf_.size(), [&](size_t k) {
      kf_reg_[k] = std::make_unique<RegistrationFrame>(kf_frames_[k], reg_);
    });
    for (size_t k = 1; k < kf_.size(); ++k) {
      PairJob job;
      job.a = static_cast<int>(k - 1);
      job.b = static_cast<int>(k);
      job.kind = "sequential";
      job.init =
          records_[kf_[k]].world_from_camera.Inverse() * records_[kf_[k - 1]].world_from_camera;
      jobs_.push_back(job);
    }
  }

  // Slam: every frame against the current keyframe. Frames are loaded in parallel a chunk at a
  // time and released once tracked (keyframes keep theirs), so memory stays bounded.
  void TrackFrames() {
    constexpr int kChunk = 64;
    std::vector<RgbdFrame> loaded(n_);
    const auto t_track = Clock::now();
    Progress progress("track", n_);
    for (int i = 0; i < n_; ++i, progress.Advance()) {
      if (i % kChunk == 0) {
        const auto t_chunk = Clock::now();
        tbb::parallel_for(i, std::min(n_, i + kChunk),
                          [&](int j) { loaded[j] = frames_.LoadWorking(j, hybrid_); });
        out_.seconds_load += Since(t_chunk);
      }
      TrackFrame(i, loaded[i]);
      loaded[i] = RgbdFrame();
    }
    progress.Finish();
    out_.seconds_tracking = Since(t_track) - out_.seconds_load;
  }

  void TrackFrame(int i, const RgbdFrame& frame_in) {
    if (ValidFraction(frame_in.depth) < 0.05) {
      out_.dropped_reason[i] = "too little valid depth";
      return;
    }
    auto frame = std::make_unique<RegistrationFrame>(frame_in, reg_);
    if (kf_.empty()) {
      AddKeyframe(i, frame_in, std::move(frame));
      anchor_[i] = 0;
      return;
    }
    const int k = NumKeyframes() - 1;
    RegistrationResult r = Register(*frame, *kf_reg_[k], kf_from_previous_, reg_);
    bool ok = Acceptable(r);
    if (!ok) {
      r = Register(*frame, *kf_reg_[k], Rigid3d(), reg_);
      ok = Acceptable(r);
    }
    if (!ok) {
      LoseTrack(i, frame_in, std::move(frame), k);
      return;
    }
    lost_in_a_row_ = 0;
    const Rigid3d kf_from_frame = r.target_from_source;
    const bool new_kf = kf_from_frame.translation.norm() > options_.keyframe_translation_m ||
                        RotationAngle(kf_from_frame.rotation, Eigen::Quaterniond::Identity()) >
                            options_.keyframe_rotation_deg * kDeg ||
                        r.stats.overlap < 0.6 || i - kf_[k] >= options_.keyframe_max_gap;
    if (new_kf) {
      AddKeyframe(i, frame_in, std::move(frame));
      prior_[i] = prior_[kf_[k]] * kf_from_frame;
      anchor_[i] = NumKeyframes() - 1;
      jobs_.push_back(TrackedKeyframePair(k, kf_from_frame, r));
      kf_from_previous_ = Rigid3d();
    } else {
      anchor_[i] = k;
      anchor_from_frame_[i] = kf_from_frame;
      prior_[i] = prior_[kf_[k]] * kf_from_frame;
      kf_from_previous_ = kf_from_frame;
    }
  }

  // A frame tracking failed on; after 5 in a row, start over from this frame as a new keyframe
  // placed at the last known pose (the pose graph's loop closures may reconnect it).
  void LoseTrack(int i, const RgbdFrame& frame_in, std::unique_ptr<RegistrationFrame> frame,
                 int k) {
    out_.dropped_reason[i] = "tracking failed";
    if (++lost_in_a_row_ < 5) return;
    AddKeyframe(i, frame_in, std::move(frame));
    prior_[i] = prior_[kf_[k]] * kf_from_previous_;
    anchor_[i] = NumKeyframes() - 1;
    out_.dropped_reason[i].clear();
    kf_from_previous_ = Rigid3d();
    lost_in_a_row_ = 0;
    LogWarning("tracking lost at frame " + frames_.stem(i) + "; restarted there");
  }

  // The sequential edge k -> k + 1 of a new keyframe, registered already (as frame -> keyframe):
  // stored in the a -> b direction.
  static PairJob TrackedKeyframePair(int k, const Rigid3d& kf_from_frame,
                                     const RegistrationResult& r) {
    PairJob job;
    job.a = k;
    job.b = k + 1;
    job.kind = "sequential";
    job.init = kf_from_frame.Inverse();
    job.result = r;
    job.result.target_from_source = kf_from_frame.Inverse();
    // Open3D's information is in the target frame of its own estimate (the old keyframe); the
    // edge's target is the new keyframe: rotate the information into it.
    Matrix6d adjoint = Matrix6d::Zero();
    const Eigen::Matrix3d Rn = kf_from_frame.rotation.toRotationMatrix().transpose();
    adjoint.topLeftCorner<3, 3>() = Rn;
    adjoint.bottomRightCorner<3, 3>() = Rn;
    job.result.information = adjoint * r.information * adjoint.transpose();
    job.accepted = true;
    return job;
  }

  // Loop closure candidates: earlier keyframes that the prior says overlap this one, the oldest
  // first (the longest loops), spread apart; when refining, those seen from a direction turned
  // further than loop_max_rotation_deg are wide (verified against the graph before they count).
  void AddProximityCandidates() {
    const int num_kf = NumKeyframes();
    if (!options_.loop_closure || num_kf <= 2) return;
    for (int b = 2; b < num_kf; ++b) {
      std::vector<int> near_view, wide_view;
      for (int a = 0; a + 1 < b; ++a) {
        const Rigid3d guess = prior_[kf_[b]].Inverse() * prior_[kf_[a]];
        const bool wide = mode_ == PoseMode::kRefine &&
                          RotationAngle(guess.rotation, Eigen::Quaterniond::Identity()) >
                              options_.loop_max_rotation_deg * kDeg;
        if (wide && options_.wide_loops_per_keyframe == 0) continue;
        const AlignmentStats s = MeasureAlignment(kf_frames_[a], kf_frames_[b], guess, 0.1, 8);
        if (s.overlap * s.fitness >= options_.min_candidate_overlap)
          (wide ? wide_view : near_view).push_back(a);
      }
      AddCandidates(b, near_view, options_.loop_candidates_per_keyframe, false);
      AddCandidates(b, wide_view, options_.wide_loops_per_keyframe, true);
    }
  }

  // Up to `count` of keyframe b's candidates, the oldest first, at least three keyframes apart.
  void AddCandidates(int b, const std::vector<int>& candidates, int count, bool wide) {
    std::vector<int> chosen;
    for (int a : candidates) {
      if (static_cast<int>(chosen.size()) >= count) break;
      if (a == b - 1) continue;
      bool near = false;
      for (int c : chosen) near = near || std::abs(c - a) < 3;
      if (near) continue;
      chosen.push_back(a);
      PairJob job;
      job.a = a;
      job.b = b;
      job.kind = wide ? "proximity-wide" : "proximity";
      job.wide = wide;
      job.init = prior_[kf_[b]].Inverse() * prior_[kf_[a]];
      jobs_.push_back(job);
    }
  }

  void ComputeKeyframeFeatures() {
    features_.resize(kf_.size());
    if (!can_use_features_) return;
    tbb::parallel_for(0, NumKeyframes(),
                      [&](int k) { features_[k] = ComputeFeatures(kf_frames_[k]); });
  }

  // Appearance candidates when tracking from scratch: keyframes the tracked poses do not bring
  // together (they may have drifted) but whose ORB features match; their initial guess comes
  // from PnP on the matches. (Device odometry drifts too little for this to add loops.)
  void AddAppearanceCandidates() {
    const int num_kf = NumKeyframes();
    if (!options_.loop_closure || !can_use_features_ || mode_ != PoseMode::kSlam || num_kf <= 3)
      return;
    std::vector<std::vector<char>> paired(num_kf, std::vector<char>(num_kf, 0));
    for (const PairJob& job : jobs_) paired[job.a][job.b] = 1;
    std::vector<std::pair<int, int>> pairs;
    for (int b = 3; b < num_kf; ++b)
      for (int a = 0; a + 3 <= b; ++a)
        if (!paired[a][b]) pairs.emplace_back(a, b);
    std::vector<std::optional<Rigid3d>> guess(pairs.size());
    std::vector<int> matches(pairs.size(), 0);
    tbb::parallel_for(size_t{0}, pairs.size(), [&](size_t p) {
      const auto [a, b] = pairs[p];
      guess[p] = FeaturePose(*features_[a], *features_[b], kf_frames_[b].camera, &matches[p]);
    });
    std::vector<int> per_kf(num_kf, 0);
    std::vector<size_t> order(pairs.size());
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(),
              [&](size_t x, size_t y) { return matches[x] > matches[y]; });
    for (size_t p : order) {
      const auto [a, b] = pairs[p];
      if (!guess[p] || matches[p] < options_.min_appearance_matches) continue;
      if (per_kf[b] >= 2) continue;
      ++per_kf[b];
      PairJob job;
      job.a = a;
      job.b = b;
      job.kind = "appearance";
      job.init = *guess[p];
      jobs_.push_back(job);
    }
  }

  // Why a registered pair is rejected, or empty: convergence, overlap, fitness, rmse, and
  // agreement with the prior poses (for appearance pairs too: their PnP guess only seeds it).
  std::string Gate(const PairJob& job) const {
    const RegistrationResult& r = job.result;
    if (!r.converged) return "did not converge";
    if (r.stats.overlap < options_.min_overlap) return "too little overlap";
    if (r.stats.fitness < options_.min_fitness) return "low fitness";
    if (r.stats.rmse > options_.max_rmse_m) return "high rmse";
    const Rigid3d prior_rel = prior_[kf_[job.b]].Inverse() * prior_[kf_[job.a]];
    const Rigid3d dev = prior_rel.Inverse() * r.target_from_source;
    const double dist = (prior_[kf_[job.a]].translation - prior_[kf_[job.b]].translation).norm();
    const double t_gate = mode_ == PoseMode::kRefine ? 0.04 + 0.04 * dist : 0.3 + 0.1 * dist;
    const double r_gate = (mode_ == PoseMode::kRefine ? 3.0 + 2.0 * dist : 15.0) * kDeg;
    if (dev.translation.norm() > t_gate ||
        RotationAngle(dev.rotation, Eigen::Quaterniond::Identity()) > r_gate)
      return "disagrees with the prior";
    return "";
  }

  // One pair from its guess; when the gate rejects it, once more from an ORB + PnP guess.
  void RegisterPair(PairJob* job) const {
    job->result = Register(*kf_reg_[job->a], *kf_reg_[job->b], job->init, reg_);
    job->reason = Gate(*job);
    if (!job->reason.empty() && can_use_features_) {
      int matches = 0;
      const auto guess =
          FeaturePose(*features_[job->a], *features_[job->b], kf_frames_[job->b].camera, &matches);
      if (guess) {
        PairJob retry = *job;
        retry.result = Register(*kf_reg_[job->a], *kf_reg_[job->b], *guess, reg_);
        retry.reason = Gate(retry);
        if (retry.reason.empty()) {
          *job = retry;
          job->kind += "+features";
        }
      }
    }
    job->accepted = job->reason.empty();
  }

  // All pairs that still need it, in parallel.
  void RegisterPairs() {
    Progress progress("register", static_cast<long long>(jobs_.size()), "pairs");
    tbb::parallel_for(size_t{0}, jobs_.size(), [&](size_t j) {
      if (!jobs_[j].accepted) RegisterPair(&jobs_[j]);
      progress.Advance();
    });
  }

  // One pose graph over the keyframes: odometry edges and a gravity prior (refine), the
  // accepted registrations (robust, except tracking's sequential backbone), keyframe 0 fixed.
  void BuildPoseGraph() {
    const int num_kf = NumKeyframes();
    for (int k = 0; k < num_kf; ++k) graph_.world_from_node.push_back(prior_[kf_[k]]);
    graph_.fixed_node = 0;
    edge_of_job_.assign(jobs_.size(), -1);
    if (mode_ == PoseMode::kRefine) AddOdometryEdges();
    for (size_t j = 0; j < jobs_.size(); ++j) {
      if (!jobs_[j].accepted || jobs_[j].wide) continue;
      AddRegistrationEdge(j);
    }
  }

  void AddRegistrationEdge(size_t j) {
    PoseGraphEdge e;
    e.source = jobs_[j].a;
    e.target = jobs_[j].b;
    e.target_from_source = jobs_[j].result.target_from_source;
    e.sqrt_information = SqrtInformationFromRegistration(jobs_[j].result.information,
                                                         mode_ == PoseMode::kRefine
                                                             ? options_.refine_registration_sigma_m
                                                             : options_.registration_sigma_m);
    e.robust = !(mode_ == PoseMode::kSlam && jobs_[j].kind == "sequential");
    edge_of_job_[j] = static_cast<int>(graph_.edges.size());
    graph_.edges.push_back(e);
  }

  // Wide loops (refine), kept out of the first solution, join the graph where they agree with it
  // to within wide_loop_gate_m and half a degree; then the graph is solved again.
  void AddVerifiedWideLoops() {
    bool added = false;
    const double gate = options_.wide_loop_gate_m;
    for (size_t j = 0; j < jobs_.size(); ++j) {
      PairJob& job = jobs_[j];
      if (!job.wide || !job.accepted) continue;
      const Rigid3d predicted =
          graph_.world_from_node[job.b].Inverse() * graph_.world_from_node[job.a];
      const Rigid3d dev = predicted.Inverse() * job.result.target_from_source;
      if (dev.translation.norm() > gate ||
          RotationAngle(dev.rotation, Eigen::Quaterniond::Identity()) > 0.5 * kDeg) {
        job.accepted = false;
        job.reason = "disagrees with the graph without it";
        continue;
      }
      AddRegistrationEdge(j);
      added = true;
    }
    if (added) SolveAndPrune();
  }

  void AddOdometryEdges() {
    const int num_kf = NumKeyframes();
    for (int k = 1; k < num_kf; ++k) {
      PoseGraphEdge e;
      e.source = k - 1;
      e.target = k;
      e.target_from_source = prior_[kf_[k]].Inverse() * prior_[kf_[k - 1]];
      const double d = e.target_from_source.translation.norm();
      e.sqrt_information = SqrtInformationFromSigmas(
          (options_.odometry_sigma_deg + options_.odometry_sigma_deg_per_m * d) * kDeg,
          options_.odometry_sigma_m + options_.odometry_sigma_per_m * d +
              JumpsBetween(kf_[k - 1], kf_[k]));
      graph_.edges.push_back(e);
    }
    if (frames_.info().gravity_aligned) {
      graph_.gravity_sigma_rad = options_.gravity_sigma_deg * kDeg;
      for (int k = 0; k < num_kf; ++k)
        graph_.up_in_camera.push_back(prior_[kf_[k]].rotation.conjugate() * graph_.world_up);
    }
  }

  // Solves; drops robust edges the solution does not support, then solves again.
  void SolveAndPrune() {
    summary_ = OptimizePoseGraph(&graph_);
    constexpr double kChi2Gate = 40.0;
    bool pruned = false;
    for (size_t j = 0; j < jobs_.size(); ++j) {
      const int e = edge_of_job_[j];
      if (e < 0 || !graph_.edges[e].robust) continue;
      if (summary_.edge_chi2[e] > kChi2Gate) {
        graph_.edges[e].active = false;
        jobs_[j].accepted = false;
        jobs_[j].reason = "inconsistent with the pose graph";
        pruned = true;
      }
    }
    if (pruned) {
      for (int k = 0; k < NumKeyframes(); ++k) graph_.world_from_node[k] = prior_[kf_[k]];
      summary_ = OptimizePoseGraph(&graph_);
    }
  }

  void ReportEdges() {
    for (size_t j = 0; j < jobs_.size(); ++j) {
      MappingEdge e;
      e.source_frame = kf_[jobs_[j].a];
      e.target_frame = kf_[jobs_[j].b];
      e.kind = jobs_[j].kind;
      e.accepted = jobs_[j].accepted;
      e.reason = jobs_[j].reason;
      e.fitness = jobs_[j].result.stats.fitness;
      e.overlap = jobs_[j].result.stats.overlap;
      e.rmse = jobs_[j].result.stats.rmse;
      e.chi2 = edge_of_job_[j] >= 0 ? summary_.edge_chi2[edge_of_job_[j]] : 0.0;
      if (e.kind != "sequential") (e.accepted ? out_.loops_accepted : out_.loops_rejected)++;
      out_.edges.push_back(e);
    }
  }

  void PlaceFrames() {
    if (mode_ == PoseMode::kRefine) {
      PlaceByCorrectedOdometry();
    } else {
      PlaceByTracking();
    }
    for (int i = 0; i < n_; ++i) {
      out_.max_correction_m = std::max(
          out_.max_correction_m,
          (out_.world_from_camera[i].translation - records_[i].world_from_camera.translation)
              .norm());
    }
  }

  // Non-keyframes: their odometry, corrected by the interpolated keyframe corrections.
  void PlaceByCorrectedOdometry() {
    const int num_kf = NumKeyframes();
    const std::vector<Rigid3d>& refined_kf = graph_.world_from_node;
    std::vector<Rigid3d> correction(num_kf);
    for (int k = 0; k < num_kf; ++k) correction[k] = refined_kf[k] * prior_[kf_[k]].Inverse();
    int k = 0;
    for (int i = 0; i < n_; ++i) {
      while (k + 1 < num_kf && kf_[k + 1] <= i) ++k;
      Rigid3d c = correction[k];
      if (i > kf_[k] && k + 1 < num_kf) {
        // Linear in time; across a jump, a step at the jump.
        const double jumps = JumpsBetween(kf_[k], kf_[k + 1]);
        const double s = jumps > 0 ? JumpsBetween(kf_[k], i) / jumps
                                   : double(i - kf_[k]) / double(kf_[k + 1] - kf_[k]);
        c = Interpolate(correction[k], correction[k + 1], s);
      } else if (i < kf_[0]) {
        c = correction[0];
      }
      out_.world_from_camera[i] = c * records_[i].world_from_camera;
    }
  }

  // Tracked frames: their keyframe's refined pose and their pose relative to it; frames that
  // could not be tracked: the pose of the nearest tracked frame before them.
  void PlaceByTracking() {
    const int num_kf = NumKeyframes();
    const std::vector<Rigid3d>& refined_kf = graph_.world_from_node;
    for (int i = 0; i < n_; ++i) {
      if (anchor_[i] >= 0) {
        out_.world_from_camera[i] = anchor_[i] < num_kf && kf_[anchor_[i]] == i
                                        ? refined_kf[anchor_[i]]
                                        : refined_kf[anchor_[i]] * anchor_from_frame_[i];
      }
    }
    int last_good = -1;
    for (int i = 0; i < n_; ++i) {
      if (anchor_[i] >= 0)
        last_good = i;
      else if (last_good >= 0)
        out_.world_from_camera[i] = out_.world_from_camera[last_good];
    }
  }

  const SceneFrames& frames_;
  const MappingOptions& options_;
  const std::vector<FrameRecord>& records_;
  const int n_;
  MappingResult out_;
  PoseMode mode_ = PoseMode::kKeep;
  bool hybrid_ = false, can_use_features_ = false;
  RegistrationOptions reg_;
  // Keyframe number -> frame position, their working frames and prepared registration frames.
  std::vector<int> kf_;
  std::vector<RgbdFrame> kf_frames_;
  std::vector<std::unique_ptr<RegistrationFrame>> kf_reg_;
  std::vector<std::optional<Features>> features_;
  // Tracking: each frame's keyframe and pose relative to it.
  std::vector<int> anchor_;
  std::vector<Rigid3d> anchor_from_frame_;
  Rigid3d kf_from_previous_;
  int lost_in_a_row_ = 0;
  std::vector<Rigid3d> prior_;  // the graph's initial poses
  std::vector<double> jump_;    // per step of the odometry (FindJumps)
  std::vector<PairJob> jobs_;
  PoseGraph graph_;
  std::vector<int> edge_of_job_;
  PoseGraphSummary summary_;
};

}  // namespace

std::vector<double> FindOdometryJumps(const std::vector<Rigid3d>& world_from_camera,
                                      const std::vector<double>& timestamps, double threshold_m) {
  const int n = static_cast<int>(world_from_camera.size());
  std::vector<double> jump(std::max(0, n - 1), 0.0);
  // Steps compared as velocities where the timestamps increase (a dropped frame makes a step
  // twice as long, not a jump), as steps per frame otherwise.
  bool timed = static_cast<int>(timestamps.size()) == n;
  for (int i = 0; timed && i + 1 < n; ++i) timed = timestamps[i + 1] > timestamps[i];
  auto dt = [&](int i) { return timed ? timestamps[i + 1] - timestamps[i] : 1.0; };
  auto velocity = [&](int i) -> Eigen::Vector3d {
    return (world_from_camera[i + 1].translation - world_from_camera[i].translation) / dt(i);
  };
  std::vector<double> excess(jump.size(), 0.0);
  for (int i = 1; i + 2 < n; ++i)
    excess[i] = (velocity(i) - 0.5 * (velocity(i - 1) + velocity(i + 1))).norm() * dt(i);
  for (int i = 1; i + 2 < n; ++i) {
    if (excess[i] > threshold_m && excess[i] >= excess[i - 1] && excess[i] >= excess[i + 1])
      jump[i] = excess[i];
  }
  return jump;
}

MappingResult EstimatePoses(const SceneFrames& frames, const MappingOptions& options) {
  options.Validate();
  return Mapper(frames, options).Run();
}

}  // namespace scenelabel

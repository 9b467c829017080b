// Camera poses for a scene: keep the input poses, refine device odometry (keyframe registration,
// loop closures, one pose graph, non-keyframes placed by their odometry), or track from scratch
// (frame-to-keyframe RGB-D odometry or ICP, then the same loop closures and pose graph).
#pragma once

#include <string>
#include <vector>

#include "scenelabel/geometry/rigid3d.h"
#include "scenelabel/recon/registration.h"
#include "scenelabel/recon/scene_frames.h"

namespace scenelabel {

enum class PoseMode { kAuto, kKeep, kRefine, kSlam };
const char* PoseModeName(PoseMode mode);
PoseMode ParsePoseMode(const std::string& name);  // throws OptionError("mode", ...)

struct MappingOptions {
  PoseMode mode = PoseMode::kAuto;  // auto: refine odometry, track when the scene has no poses,
                                    // keep ground-truth poses
  bool geometric_only = false;      // point-to-plane ICP even when the scene has colour
  double keyframe_translation_m = 0.10;
  double keyframe_rotation_deg = 10.0;
  int keyframe_max_gap = 30;  // frames
  bool loop_closure = true;
  int loop_candidates_per_keyframe = 6;
  // Refine: loop candidates between views turned further apart than this are wide. Wide-baseline
  // registrations of phone depth can carry errors of centimetres that agree with each other, so
  // the graph cannot prune them (clutter dev seed 1007: 30 mm median beyond 40 degrees, against
  // 0.4 mm under 10). Up to wide_loops_per_keyframe of them per keyframe are registered, kept out
  // of the first solution, and added where they agree with it to within wide_loop_gate_m (off by
  // default: better on the clutter benchmark's dev seeds, not on its test seeds).
  double loop_max_rotation_deg = 35.0;
  int wide_loops_per_keyframe = 0;
  double wide_loop_gate_m = 0.01;
  double min_candidate_overlap = 0.3;
  bool use_features = true;  // ORB + PnP when registration from the prior fails, and for
                             // appearance loop candidates
  int min_appearance_matches = 60;
  // Acceptance of a registration.
  double min_fitness = 0.7;
  double min_overlap = 0.25;
  double max_rmse_m = 0.012;
  // Weights of the pose graph.
  double registration_sigma_m = 0.003;                           // tracking from scratch
  double refine_registration_sigma_m = 0.001;                    // refining device odometry
  double odometry_sigma_m = 0.002, odometry_sigma_per_m = 0.02;  // translation
  double odometry_sigma_deg = 0.1, odometry_sigma_deg_per_m = 1.0;
  double gravity_sigma_deg = 0.2;
  // A relocalisation jump of the device odometry: a step between two frames that differs from
  // its neighbours' steps by more than this. The odometry edge across it loses that much
  // confidence, and the frames between two keyframes take the correction up to the jump from the
  // keyframe before it and after the jump from the keyframe after it. 0 turns it off.
  double odometry_jump_m = 0.005;
  RegistrationOptions registration;

  void Validate() const;  // throws OptionError naming the field
};

struct MappingEdge {
  int source_frame = 0, target_frame = 0;
  std::string kind;  // "sequential", "proximity", "appearance"
  bool accepted = false;
  std::string reason;  // why rejected
  double fitness = 0, overlap = 0, rmse = 0, chi2 = 0;
};

struct MappingResult {
  PoseMode mode = PoseMode::kKeep;
  RegistrationMethod method = RegistrationMethod::kHybrid;
  std::vector<Rigid3d> world_from_camera;   // one per frame
  std::vector<int> keyframes;               // frame positions (0-based rows of frames.csv)
  std::vector<std::string> dropped_reason;  // one per frame; empty = used
  std::vector<MappingEdge> edges;
  int loops_accepted = 0, loops_rejected = 0;
  double seconds_load = 0, seconds_tracking = 0, seconds_registration = 0, seconds_graph = 0;
  double max_correction_m = 0.0;  // largest change of a camera position against the input pose
  std::vector<RgbdFrame> keyframe_frames;  // working frames of the keyframes (for scoring)
};

// Relocalisation jumps of device odometry: per step from frame i to i + 1, the jump's size in
// metres, or 0. A step is a jump where its velocity differs from the mean of the velocities
// before and after it by more than threshold_m over the step's time, and by more than its
// neighbours' do (a jump makes those two differ by half as much). Hand motion changes the step
// by about a millimetre a frame at most. Without increasing timestamps (one per pose), every step
// takes the same time.
std::vector<double> FindOdometryJumps(const std::vector<Rigid3d>& world_from_camera,
                                      const std::vector<double>& timestamps, double threshold_m);

MappingResult EstimatePoses(const SceneFrames& frames, const MappingOptions& options);

}  // namespace scenelabel

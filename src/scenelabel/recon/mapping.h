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
  double min_candidate_overlap = 0.3;
  bool use_features = true;  // ORB + PnP when registration from the prior fails, and for
                             // appearance loop candidates
  int min_appearance_matches = 60;
  // Acceptance of a registration.
  double min_fitness = 0.7;
  double min_overlap = 0.25;
  double max_rmse_m = 0.012;
  // Weights of the pose graph.
  double registration_sigma_m = 0.003;
  double odometry_sigma_m = 0.002, odometry_sigma_per_m = 0.02;  // translation
  double odometry_sigma_deg = 0.1, odometry_sigma_deg_per_m = 1.0;
  double gravity_sigma_deg = 0.2;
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

MappingResult EstimatePoses(const SceneFrames& frames, const MappingOptions& options);

}  // namespace scenelabel

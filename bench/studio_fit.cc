// Benchmark of the one-click fit: for each object of integrated synthetic scenes, one click (a ray
// from a camera position of the capture that sees the object, aimed at the middle of its true
// box, or its upper middle with --upper, through a pixel where the true instance mask shows the
// object: the user clicks what they see, not a container's wall in front of it), and the 3D IoU of
// the fitted box against the true box, for three fits: the region growing of FitBoxAtHit, the scene
// segment at the default level (FitSegment) and the segment with the class's size from
// metadata.json as a prior; the last also with round objects (truth_boxes.h) scored at the fit's
// yaw. Prints a Markdown table per object class. Usage: studio_fit [--upper] <scene>...
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>
#include <vector>

#include "scenelabel/io/annotations.h"
#include "scenelabel/io/camera_intrinsics.h"
#include "scenelabel/io/image_io.h"
#include "scenelabel/io/ply_io.h"
#include "scenelabel/io/poses.h"
#include "scenelabel/io/scene_layout.h"
#include "scenelabel/segment/segment_fit.h"
#include "scenelabel/studio/box_tools.h"
#include "scenelabel/studio/scene_fit.h"
#include "truth_boxes.h"

using namespace scenelabel;
namespace fs = std::filesystem;

namespace {

struct Scores {
  std::vector<double> click, segment, prior, prior_any_yaw, any, any_class;
};

double Mean(const std::vector<double>& v) {
  double sum = 0;
  for (double x : v) sum += x;
  return v.empty() ? 0.0 : sum / v.size();
}

// Offsets in box-size units over a 9^3 grid of the box, nearest the middle first.
std::vector<Eigen::Vector3d> AimOffsets() {
  std::vector<Eigen::Vector3d> out;
  for (int i = -4; i <= 4; ++i)
    for (int j = -4; j <= 4; ++j)
      for (int k = -4; k <= 4; ++k) out.emplace_back(i / 9.0, j / 9.0, k / 9.0);
  std::stable_sort(out.begin(), out.end(), [](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    return a.squaredNorm() < b.squaredNorm();
  });
  return out;
}

// Whether p lies in another object's true box that is smaller than this one's (an object standing
// in this one's box, like a bottle between a scooter's wheels): a click there is on that object.
bool OnAnotherObject(const Annotations& truth, const BoxAnnotation& object,
                     const Eigen::Vector3d& p) {
  for (const BoxAnnotation& other : truth.boxes)
    if (&other != &object && other.box.Volume() < object.box.Volume() && other.box.Contains(p))
      return true;
  return false;
}

// The true instance masks of ground_truth/instance/, one per capture frame in the order of
// trajectory.log, read when first asked for. A scene without them (real data) has none.
class TrueMasks {
 public:
  TrueMasks(const SceneLayout& layout, size_t frames) : masks_(frames) {
    if (!fs::is_directory(layout.GroundTruth().InstanceDir())) return;
    for (const auto& entry : fs::directory_iterator(layout.GroundTruth().InstanceDir()))
      if (entry.path().extension() == ".png") paths_.push_back(entry.path());
    std::sort(paths_.begin(), paths_.end());
    if (!paths_.empty() && paths_.size() != frames) {
      std::fprintf(stderr, "%s: %zu instance masks for %zu poses\n",
                   layout.GroundTruth().InstanceDir().c_str(), paths_.size(), frames);
      std::exit(2);
    }
  }
  // Whether frame i shows instance `value` (box index + 1) at pixel `uv`; true without masks.
  bool Shows(size_t i, const Eigen::Vector2d& uv, int value) {
    return paths_.empty() || At(i, uv) == value;
  }

 private:
  // The instance value (box index + 1, 0 for none) at pixel `uv` of frame i; -1 outside.
  int At(size_t i, const Eigen::Vector2d& uv) {
    if (masks_[i].empty()) masks_[i] = ReadDepthPng(paths_[i]);
    const int col = static_cast<int>(std::lround(uv.x())),
              row = static_cast<int>(std::lround(uv.y()));
    if (col < 0 || row < 0 || col >= masks_[i].cols || row >= masks_[i].rows) return -1;
    return masks_[i].at<uint16_t>(row, col);
  }

  std::vector<fs::path> paths_;
  std::vector<cv::Mat> masks_;
};

// The user's click on true object k: the capture's camera that sees `aim` first, on the object
// (its true mask at that pixel); where none does (the middle of a scooter's box is air), the
// nearest point of a grid over the box that one does: the user clicks on the object, near its
// middle. Empty when no camera sees the object's surface in the mesh.
std::optional<SurfaceHit> FindClick(const ScenePicker& picker, const Annotations& truth, size_t k,
                                    const Eigen::Vector3d& aim, const std::vector<Rigid3d>& poses,
                                    const PinholeCamera& camera, TrueMasks* masks) {
  const BoxAnnotation& object = truth.boxes[k];
  const OrientedBox& t = object.box;
  for (const Eigen::Vector3d& offset : AimOffsets()) {
    const Eigen::Vector3d point = aim + t.rotation * offset.cwiseProduct(t.dimensions);
    for (size_t i = 0; i < poses.size(); i += 5) {
      const Eigen::Vector3d in_camera = poses[i].Inverse() * point;
      if (in_camera.z() < 0.05 ||
          !masks->Shows(i, camera.Project(in_camera), static_cast<int>(k + 1)))
        continue;
      ViewRay ray;
      ray.origin = poses[i].translation;
      ray.direction = (point - ray.origin).normalized();
      std::optional<SurfaceHit> hit = picker.Pick(ray);
      if (hit && t.Contains(hit->point, 0.01) && !OnAnotherObject(truth, object, hit->point))
        return hit;
    }
  }
  return std::nullopt;
}

void FitScene(const fs::path& scene, bool upper, std::map<std::string, Scores>* by_class) {
  const SceneLayout layout(scene);
  const Mesh mesh = ReadMesh(layout.IntegratedMesh());
  const SurfaceGraph graph = BuildSurfaceGraph(mesh);
  const SceneSegments segments = SegmentScene(graph);
  const ScenePicker picker(mesh);
  const TruthBoxes truth_boxes = ReadTruthBoxes(layout.GroundTruth().Boxes());
  const Annotations& truth = truth_boxes.annotations;
  const fs::path metadata_file = layout.FindMetadata();  // none in real scenes
  const DatasetMetadata metadata =
      metadata_file.empty() ? DatasetMetadata{} : ReadMetadata(metadata_file);
  const std::vector<Rigid3d> poses = ReadTrajectoryLog(layout.TrajectoryLog());
  const PinholeCamera camera = ReadCameraIntrinsics(layout.Intrinsics()).color;
  TrueMasks masks(layout, poses.size());
  // Without metadata (real data), the truth's own class names (SUN RGB-D's class_names).
  const nlohmann::json names =
      truth.extra.contains("class_names") ? truth.extra["class_names"] : nlohmann::json::array();
  const Eigen::Vector3d up = EstimateSceneUp(layout, graph, segments);  // +y with gravity
  for (size_t k = 0; k < truth.boxes.size(); ++k) {
    const BoxAnnotation& object = truth.boxes[k];
    const OrientedBox& t = object.box;
    const Eigen::Vector3d aim =
        t.center + t.rotation * Eigen::Vector3d(0, upper ? 0.25 * t.dimensions.y() : 0.0, 0);
    const ClassInfo* c = metadata.Find(object.class_id);
    const Eigen::Vector3d prior = c ? c->size : Eigen::Vector3d::Zero();
    double click = 0, segment = 0, with_prior = 0, prior_any_yaw = 0, any_iou = 0, any_class = 0;
    const std::optional<SurfaceHit> hit = FindClick(picker, truth, k, aim, poses, camera, &masks);
    if (hit) {
      const auto fit = FitBoxAtHit(picker, *hit, up);
      click = fit ? BoxIou3d(fit->box, t) : 0.0;
      SegmentFitOptions fo;
      if (const char* e = std::getenv("FIT_LEVEL")) fo.level = std::atof(e);
      if (const char* e = std::getenv("FIT_SIDE_YAW")) fo.side_yaw_min_agreement = std::atof(e);
      if (const char* e = std::getenv("FIT_MAX_LEVEL")) fo.max_level = std::atof(e);
      if (const char* e = std::getenv("FIT_LEVEL_WEIGHT")) fo.level_weight = std::atof(e);
      if (const char* e = std::getenv("FIT_UNSEEN_FILL")) fo.unseen_fill = std::atof(e);
      if (const char* e = std::getenv("FIT_UNSEEN_BIAS")) fo.unseen_min_bias = std::atof(e);
      if (const char* e = std::getenv("FIT_UNSEEN_RATIO")) fo.unseen_max_ratio = std::atof(e);
      if (const char* e = std::getenv("FIT_UNSEEN_TOP")) fo.unseen_max_top_cover = std::atof(e);
      const auto seg = FitSegment(graph, segments, hit->triangle, up, nullptr, fo);
      segment = seg ? BoxIou3d(seg->box, t) : 0.0;
      const auto pri = FitSegment(graph, segments, hit->triangle, up, c ? &prior : nullptr, fo);
      with_prior = pri ? BoxIou3d(pri->box, t) : 0.0;
      prior_any_yaw = pri ? BoxIou3d(pri->box, TruthFor(pri->box, t, truth_boxes.round[k])) : 0.0;
      std::vector<Eigen::Vector3d> sizes;
      for (const ClassInfo& ci : metadata.classes) sizes.push_back(ci.size);
      int guessed = -1;
      const auto any = FitSegmentAnyClass(graph, segments, hit->triangle, up, sizes, &guessed, fo);
      any_iou = any ? BoxIou3d(any->box, t) : 0.0;
      any_class = guessed >= 0 && metadata.classes[guessed].class_id == object.class_id;
      if (std::getenv("STUDIO_FIT_DEBUG") && pri) {
        const Eigen::Vector3d d = pri->box.dimensions, e = t.dimensions;
        std::fprintf(stderr,
                     "  true %.3f %.3f %.3f at %.2f %.2f %.2f, fit %.3f %.3f %.3f at %.2f %.2f "
                     "%.2f, level %.2f\n",
                     e.x(), e.y(), e.z(), t.center.x(), t.center.y(), t.center.z(), d.x(), d.y(),
                     d.z(), pri->box.center.x(), pri->box.center.y(), pri->box.center.z(),
                     segments.nodes[pri->node].level);
      }
    }
    const std::string class_name = c ? c->name
                                   : object.class_id < static_cast<int>(names.size())
                                       ? names[object.class_id].get<std::string>()
                                       : std::to_string(object.class_id);
    Scores& s = (*by_class)[class_name];
    s.click.push_back(click);
    s.segment.push_back(segment);
    s.prior.push_back(with_prior);
    s.prior_any_yaw.push_back(prior_any_yaw);
    s.any.push_back(any_iou);
    s.any_class.push_back(any_class);
    std::fprintf(stderr, "%s %s: %.3f %.3f %.3f\n", scene.filename().c_str(), class_name.c_str(),
                 click, segment, with_prior);
  }
}

}  // namespace

int main(int argc, char** argv) {
  bool upper = false;
  std::vector<fs::path> scenes;
  for (int a = 1; a < argc; ++a) {
    if (std::string(argv[a]) == "--upper")
      upper = true;
    else
      scenes.emplace_back(argv[a]);
  }
  if (scenes.empty()) {
    std::fprintf(stderr, "usage: studio_fit [--upper] <integrated synth scene>...\n");
    return 2;
  }
  std::map<std::string, Scores> by_class;
  for (const fs::path& scene : scenes) FitScene(scene, upper, &by_class);
  std::printf(
      "| object class | objects | region growing | segment | segment + class size | the same, "
      "round objects at any yaw | segment + best class size (class right) |\n"
      "|---|---|---|---|---|---|---|\n");
  Scores all;
  for (const auto& [name, s] : by_class) {
    std::printf("| %s | %zu | %.3f | %.3f | %.3f | %.3f | %.3f (%.2f) |\n", name.c_str(),
                s.click.size(), Mean(s.click), Mean(s.segment), Mean(s.prior),
                Mean(s.prior_any_yaw), Mean(s.any), Mean(s.any_class));
    all.click.insert(all.click.end(), s.click.begin(), s.click.end());
    all.segment.insert(all.segment.end(), s.segment.begin(), s.segment.end());
    all.prior.insert(all.prior.end(), s.prior.begin(), s.prior.end());
    all.prior_any_yaw.insert(all.prior_any_yaw.end(), s.prior_any_yaw.begin(),
                             s.prior_any_yaw.end());
    all.any.insert(all.any.end(), s.any.begin(), s.any.end());
    all.any_class.insert(all.any_class.end(), s.any_class.begin(), s.any_class.end());
  }
  std::printf("| **all** | %zu | %.3f | %.3f | %.3f | %.3f | %.3f (%.2f) |\n", all.click.size(),
              Mean(all.click), Mean(all.segment), Mean(all.prior), Mean(all.prior_any_yaw),
              Mean(all.any), Mean(all.any_class));
  return 0;
}

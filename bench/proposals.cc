// Benchmark of `scenelabel propose` (ProposeForScene, what the command writes): on integrated
// scenes with ground truth, the proposals are matched to the annotated objects' true boxes
// (greedily, best 3D IoU first, at 3D IoU >= 0.5). Recall: matched objects over objects. A proposal
// that matches none of them but overlaps furniture the benchmark placed
// (ground_truth/distractors.json, 3D IoU >= 0.3) is counted apart; any other unmatched proposal is
// a false positive, and precision is matched over matched + false positives. A round object's true
// box (truth_boxes.h) is matched at each proposal's yaw. Class: the share of
// matched proposals whose class is the object's. Usage: proposals <scene>...
#include "scenelabel/segment/proposals.h"

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "scenelabel/io/annotations.h"
#include "scenelabel/io/scene_layout.h"
#include "scenelabel/studio/scene_fit.h"
#include "truth_boxes.h"

using namespace scenelabel;
namespace fs = std::filesystem;

namespace {

struct Counts {
  int objects = 0, proposals = 0, matched = 0, furniture = 0, false_positives = 0, right_class = 0;
  void Add(const Counts& o) {
    objects += o.objects;
    proposals += o.proposals;
    matched += o.matched;
    furniture += o.furniture;
    false_positives += o.false_positives;
    right_class += o.right_class;
  }
};

// PROPOSALS_DEBUG: each object no proposal matched, with the proposal nearest it (best IoU).
void PrintMisses(const fs::path& scene, const TruthBoxes& truth,
                 const std::vector<ProposalAnnotation>& proposals,
                 const std::vector<char>& object_taken, const Eigen::Vector3d& up) {
  for (size_t o = 0; o < truth.annotations.boxes.size(); ++o) {
    if (object_taken[o]) continue;
    const OrientedBox& t = truth.annotations.boxes[o].box;
    double best = 0;
    int bp = -1;
    for (size_t p = 0; p < proposals.size(); ++p) {
      const OrientedBox& box = proposals[p].box.box;
      const double iou = UprightBoxIou(box, TruthFor(box, t, truth.round[o]), up);
      if (iou > best) best = iou, bp = static_cast<int>(p);
    }
    std::fprintf(stderr, "%s: class %d (%.3f %.3f %.3f) missed, nearest IoU %.2f", scene.c_str(),
                 truth.annotations.boxes[o].class_id, t.dimensions.x(), t.dimensions.y(),
                 t.dimensions.z(), best);
    if (bp >= 0) {
      const OrientedBox& b = proposals[bp].box.box;
      std::fprintf(stderr, " (%.3f %.3f %.3f, score %.2f)", b.dimensions.x(), b.dimensions.y(),
                   b.dimensions.z(), proposals[bp].score);
    }
    std::fprintf(stderr, "\n");
  }
}

Counts EvaluateScene(const fs::path& scene) {
  const SceneLayout layout(scene);
  ProposalOptions options;
  if (const char* e = std::getenv("FIT_SIDE_YAW"))
    options.fit.side_yaw_min_agreement = std::atof(e);
  if (const char* e = std::getenv("PROPOSALS_LEDGE")) options.ledge_margin_m = std::atof(e);
  if (const char* e = std::getenv("PROPOSALS_LEDGE_COVER")) options.ledge_min_cover = std::atof(e);
  if (const char* e = std::getenv("PROPOSALS_LEDGE_SCORE")) options.ledge_min_score = std::atof(e);
  if (std::getenv("PROPOSALS_FOOTPRINT_BOX")) options.box_with_side_yaw = false;
  if (std::getenv("PROPOSALS_KEEP_ALL")) options.max_iou = options.max_inside_fraction = 1;
  const SceneProposals found = ProposeForScene(scene, options);
  const std::vector<ProposalAnnotation>& proposals = found.proposals;
  const Eigen::Vector3d& up = found.up;
  const TruthBoxes truth_boxes = ReadTruthBoxes(layout.GroundTruth().Boxes());
  const Annotations& truth = truth_boxes.annotations;
  const fs::path distractor_file = layout.GroundTruth().Distractors();
  const Annotations furniture =
      fs::exists(distractor_file) ? ReadAnnotations(distractor_file) : Annotations();
  Counts c;
  c.objects = static_cast<int>(truth.boxes.size());
  c.proposals = static_cast<int>(proposals.size());
  std::vector<char> object_taken(truth.boxes.size(), 0), proposal_taken(proposals.size(), 0);
  // Greedy matching, best pair first.
  while (true) {
    double best = 0.5;
    int bo = -1, bp = -1;
    for (size_t o = 0; o < truth.boxes.size(); ++o)
      for (size_t p = 0; p < proposals.size(); ++p) {
        if (object_taken[o] || proposal_taken[p]) continue;
        const OrientedBox& box = proposals[p].box.box;
        const double iou =
            UprightBoxIou(box, TruthFor(box, truth.boxes[o].box, truth_boxes.round[o]), up);
        if (iou >= best) {
          best = iou;
          bo = static_cast<int>(o);
          bp = static_cast<int>(p);
        }
      }
    if (bo < 0) break;
    object_taken[bo] = proposal_taken[bp] = 1;
    ++c.matched;
    if (proposals[bp].box.class_id == truth.boxes[bo].class_id) ++c.right_class;
  }
  if (std::getenv("PROPOSALS_DEBUG")) PrintMisses(scene, truth_boxes, proposals, object_taken, up);
  for (size_t p = 0; p < proposals.size(); ++p) {
    if (proposal_taken[p]) continue;
    bool on_furniture = false;
    for (const BoxAnnotation& f : furniture.boxes)
      on_furniture = on_furniture || UprightBoxIou(proposals[p].box.box, f.box, up) >= 0.3;
    (on_furniture ? c.furniture : c.false_positives) += 1;
    if (std::getenv("PROPOSALS_DEBUG") && !on_furniture) {
      const OrientedBox& b = proposals[p].box.box;
      std::fprintf(stderr, "%s: false positive (%.3f %.3f %.3f) at %.2f %.2f %.2f, score %.2f\n",
                   scene.c_str(), b.dimensions.x(), b.dimensions.y(), b.dimensions.z(),
                   b.center.x(), b.center.y(), b.center.z(), proposals[p].score);
    }
  }
  return c;
}

void PrintRow(const std::string& name, const Counts& c) {
  const double recall = c.objects ? double(c.matched) / c.objects : 0.0;
  const int judged = c.matched + c.false_positives;
  const double precision = judged ? double(c.matched) / judged : 0.0;
  const double cls = c.matched ? double(c.right_class) / c.matched : 0.0;
  std::printf("| %s | %d | %d | %d | %d | %d | %.2f | %.2f | %.2f |\n", name.c_str(), c.objects,
              c.proposals, c.matched, c.furniture, c.false_positives, recall, precision, cls);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: proposals <integrated scene with ground truth>...\n");
    return 2;
  }
  std::printf(
      "| scene | objects | proposals | matched | on furniture | false positives | recall | "
      "precision | class right |\n|---|---|---|---|---|---|---|---|---|\n");
  Counts all;
  for (int a = 1; a < argc; ++a) {
    const Counts c = EvaluateScene(argv[a]);
    fs::path p = fs::path(argv[a]).lexically_normal();
    if (p.filename().empty()) p = p.parent_path();
    std::string name = p.parent_path().parent_path().filename().string();
    PrintRow(name.empty() ? p.string() : name, c);
    all.Add(c);
  }
  PrintRow("**all**", all);
  return 0;
}

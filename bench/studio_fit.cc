// Benchmark of the studio's one-click fit: for each object of integrated synthetic scenes, one
// click (a ray from a camera position of the capture that sees the object, aimed at its upper
// middle), FitBoxAtHit, and the 3D IoU of the fitted box against the true box. Prints a
// Markdown table per object class. Usage: studio_fit <scene>...
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "scenelabel/io/annotations.h"
#include "scenelabel/io/ply_io.h"
#include "scenelabel/io/poses.h"
#include "scenelabel/io/scene_layout.h"
#include "scenelabel/studio/box_tools.h"

using namespace scenelabel;
namespace fs = std::filesystem;

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: studio_fit <integrated synth scene>...\n");
    return 2;
  }
  std::map<std::string, std::vector<double>> by_class;
  for (int s = 1; s < argc; ++s) {
    const fs::path scene = argv[s];
    const SceneLayout layout(scene);
    const ScenePicker picker(ReadMesh(layout.IntegratedMesh()));
    const Annotations truth = ReadAnnotations(layout.GroundTruth().Boxes());
    const DatasetMetadata metadata = ReadMetadata(layout.FindMetadata());
    const std::vector<Rigid3d> poses = ReadTrajectoryLog(layout.TrajectoryLog());
    for (size_t k = 0; k < truth.boxes.size(); ++k) {
      const OrientedBox& t = truth.boxes[k].box;
      const Eigen::Vector3d aim =
          t.center + t.rotation * Eigen::Vector3d(0, 0.25 * t.dimensions.y(), 0);
      // The capture's camera that sees the aim point first (nothing else in between).
      double iou = 0;
      for (size_t i = 0; i < poses.size(); i += 5) {
        ViewRay ray;
        ray.origin = poses[i].translation;
        ray.direction = (aim - ray.origin).normalized();
        const auto hit = picker.Pick(ray);
        if (!hit || !t.Contains(hit->point, 0.01)) continue;
        const auto fit = FitBoxAtHit(picker, *hit, Eigen::Vector3d::UnitY());
        iou = fit ? BoxIou3d(fit->box, t) : 0.0;
        break;
      }
      const ClassInfo* c = metadata.Find(truth.boxes[k].class_id);
      by_class[c ? c->name : std::to_string(truth.boxes[k].class_id)].push_back(iou);
    }
  }
  std::printf("| object class | objects | mean 3D IoU | min |\n|---|---|---|---|\n");
  for (const auto& [name, v] : by_class) {
    double sum = 0, lo = 1;
    for (double x : v) {
      sum += x;
      lo = std::min(lo, x);
    }
    std::printf("| %s | %zu | %.3f | %.3f |\n", name.c_str(), v.size(), sum / v.size(), lo);
  }
  return 0;
}

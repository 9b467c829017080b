#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>

#include "scenelabel/cli/commands.h"
#include "scenelabel/studio/scene_fit.h"
#include "scenelabel/util/text.h"

namespace scenelabel::cli {
namespace {

ViewRay ParseRay(const std::string& text) {
  const std::vector<std::string> f = SplitFields(text, ',');
  double v[6];
  for (int k = 0; k < 6; ++k) {
    const auto x = f.size() == 6 ? ParseDouble(f[k]) : std::nullopt;
    if (!x || !std::isfinite(*x))
      throw InputError("--ray", "", "expected ox,oy,oz,dx,dy,dz (six numbers), got '" + text + "'");
    v[k] = *x;
  }
  ViewRay ray;
  ray.origin = Eigen::Vector3d(v[0], v[1], v[2]);
  ray.direction = Eigen::Vector3d(v[3], v[4], v[5]);
  return ray;
}

}  // namespace

void AddFitCommand(CLI::App& app) {
  struct Args {
    std::string scene, ray;
    int class_id = -1;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(
      "fit", "Fit a box to the object a ray meets (what the studio's Shift+click does); prints it");
  cmd->add_option("scene", args->scene, "An integrated scene folder")->required();
  cmd->add_option("--ray", args->ray,
                  "Origin and direction in scene coordinates: ox,oy,oz,dx,dy,dz")
      ->required();
  cmd->add_option("--class", args->class_id,
                  "Class id; its size in metadata.json guides the fit (default: no class, id 0)");
  cmd->callback([args]() {
    if (args->class_id < -1 || args->class_id > 1000000)
      throw InputError("--class", "", "expected a class id in 0..1000000");
    const ViewRay ray = ParseRay(args->ray);
    const std::optional<int> class_id =
        args->class_id >= 0 ? std::optional<int>(args->class_id) : std::nullopt;
    const BoxAnnotation box = FitInScene(args->scene, ray, class_id);
    Annotations one;
    one.boxes.push_back(box);
    std::printf("%s\n", AnnotationsToJson(one)["bounding_boxes"][0].dump(2).c_str());
  });
}

}  // namespace scenelabel::cli

#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "scenelabel/cli/commands.h"
#include "scenelabel/io/scene_check.h"

namespace scenelabel::cli {

void AddCheckCommand(CLI::App& app) {
  auto scenes = std::make_shared<std::vector<std::string>>();
  CLI::App* cmd = app.add_subcommand("check", "Validate scene folders and print a summary");
  cmd->add_option("scenes", *scenes, "Scene folders")->required();
  cmd->callback([scenes]() {
    for (const std::string& scene : *scenes) {
      const SceneSummary s = CheckScene(scene);
      std::printf("%s: ok\n", scene.c_str());
      std::printf("  frames      %d (%.1f s, %.2f m walked, poses: %s)\n", s.num_frames,
                  s.duration_s, s.path_length_m, s.pose_source.c_str());
      if (s.has_color) {
        std::printf("  colour      %dx%d JPEG\n", s.color_width, s.color_height);
      } else {
        std::printf("  colour      none (depth-only scene)\n");
      }
      std::printf("  depth       %dx%d PNG%s\n", s.depth_width, s.depth_height,
                  s.has_confidence ? " + confidence" : "");
      std::printf("  trajectory  %s\n",
                  s.has_trajectory ? "scene/trajectory.log" : "not integrated");
      std::printf("  mesh        %s\n", s.has_mesh ? "scene/integrated.ply" : "none");
      if (s.has_annotations) {
        std::printf("  annotations %d boxes\n", s.num_boxes);
      } else {
        std::printf("  annotations none\n");
      }
    }
  });
}

}  // namespace scenelabel::cli

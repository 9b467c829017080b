#include <memory>
#include <string>

#include "scenelabel/cli/commands.h"
#include "scenelabel/studio/app/studio_app.h"
#include "scenelabel/util/error.h"
#include "scenelabel/util/text.h"

namespace scenelabel::cli {

void AddStudioCommand(CLI::App& app) {
  struct Args {
    std::string scene, screenshot, look_at;
    StudioOptions options;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd =
      app.add_subcommand("studio", "Open the 3D annotation window on an integrated scene");
  cmd->add_option("scene", args->scene, "An integrated scene folder")->required();
  cmd->add_option("--size", args->options.width, "Window width (height = width * 5 / 8)")
      ->capture_default_str();
  cmd->add_option("--screenshot", args->screenshot,
                  "Render a few frames, save the window as PNG, exit");
  cmd->add_option("--look-at", args->look_at, "Start looking at x,y,z (scene coordinates)");
  cmd->add_option("--distance", args->options.distance, "... from this distance, metres");
  cmd->add_flag("--preview", args->options.show_preview, "Open the frame preview panel");
  cmd->add_flag("--log-status", args->options.log_status,
                "Print every new status line to stderr (for scripts and bug reports)");
  cmd->add_option("--report-frames", args->options.report_frames,
                  "Print the mean frame time over this many frames, then exit (benchmarks)");
  cmd->callback([args]() {
    StudioOptions options = args->options;
    if (options.width < 320 || options.width > 8192)
      throw InputError("--size", "", "expected a width in 320..8192");
    options.height = options.width * 5 / 8;
    options.screenshot = args->screenshot;
    if (!args->look_at.empty()) {
      const std::vector<std::string> f = SplitFields(args->look_at, ',');
      Eigen::Vector3d p;
      for (int k = 0; k < 3; ++k) {
        const auto v = f.size() == 3 ? ParseDouble(f[k]) : std::nullopt;
        if (!v) throw InputError("--look-at", "", "expected x,y,z, got '" + args->look_at + "'");
        p[k] = *v;
      }
      options.look_at = p;
    }
    const int status = RunStudio(args->scene, options);
    if (status != 0) throw InputError(args->scene, "", "studio ended with an error");
  });
}

}  // namespace scenelabel::cli

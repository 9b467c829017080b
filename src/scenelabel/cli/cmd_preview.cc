#include <cstdio>
#include <memory>
#include <string>

#include "scenelabel/cli/commands.h"
#include "scenelabel/labels/preview.h"
#include "scenelabel/util/log.h"

namespace scenelabel::cli {

void AddPreviewCommand(CLI::App& app) {
  struct Args {
    std::string scene, out, frames;
    PreviewOptions options;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(
      "preview", "Draw the labels over the colour frames (JPEGs in a folder, or an MP4)");
  cmd->add_option("scene", args->scene, "A labelled scene folder")->required();
  cmd->add_option("--out", args->out, "Folder for JPEGs, or a .mp4 file (default <scene>/preview)");
  cmd->add_option("--frames", args->frames, "Frames to draw, e.g. 0-99,150 (default all labelled)");
  cmd->add_option("--every", args->options.every, "Every N-th of them")->capture_default_str();
  cmd->add_option("--scale", args->options.scale, "Output size relative to the frames")
      ->capture_default_str();
  cmd->callback([args]() {
    PreviewOptions options = args->options;
    options.out = args->out;
    if (!args->frames.empty()) options.frames = ParseFrameList(args->frames, "--frames");
    ValidateOptions(options, {{"every", "--every"}, {"scale", "--scale"}});
    const PreviewResult r = PreviewScene(args->scene, options);
    LogInfo("preview: " + std::to_string(r.frames) + " frames -> " + r.out.string());
  });
}

}  // namespace scenelabel::cli

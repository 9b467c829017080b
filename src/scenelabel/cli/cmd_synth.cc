#include <cstdio>
#include <map>
#include <memory>
#include <string>

#include "scenelabel/cli/commands.h"
#include "scenelabel/synth/synth.h"
#include "scenelabel/util/log.h"
#include "scenelabel/util/text.h"

namespace scenelabel::cli {

void AddSynthCommand(CLI::App& app) {
  struct Args {
    std::string out;
    SynthOptions options;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(
      "synth",
      "Write a synthetic Stray Scanner capture of a room with objects, with exact "
      "ground truth (poses, boxes, instance masks, mesh)");
  cmd->add_option("out", args->out, "Output capture folder")->required();
  cmd->add_option("--seed", args->options.seed, "Random seed (same seed, same capture)")
      ->capture_default_str();
  cmd->add_option("--frames", args->options.frames, "Number of frames")->capture_default_str();
  cmd->add_option("--preset", args->options.preset,
                  "simple: five kinds of objects apart on a floor; clutter: the paper's eight "
                  "categories close together among furniture, loose overlapping boxes, ARKit-like "
                  "drift")
      ->transform(CLI::CheckedTransformer(
          std::map<std::string, SynthPreset>{{"simple", SynthPreset::kSimple},
                                             {"clutter", SynthPreset::kClutter}},
          CLI::ignore_case))
      ->default_str("simple");
  cmd->add_option("--layout", args->options.layout,
                  "clutter: auto (from the seed), touching, side-by-side, stacked, table, shelf, "
                  "container, wall, or thin-pole (one 1.5 cm pole alone, chosen by name only)")
      ->capture_default_str();
  cmd->add_option("--objects", args->options.objects,
                  "Number of objects (1..12; 0: the preset's, simple 5, clutter 6..8)")
      ->capture_default_str();
  cmd->add_option("--noise", args->options.noise,
                  "Scale of depth noise and odometry drift (0 = exact)")
      ->capture_default_str();
  cmd->add_option("--width", args->options.color_width, "Colour width")->capture_default_str();
  cmd->add_option("--height", args->options.color_height, "Colour height")->capture_default_str();
  cmd->add_option("--depth-width", args->options.depth_width, "Depth width")->capture_default_str();
  cmd->add_option("--depth-height", args->options.depth_height, "Depth height")
      ->capture_default_str();
  cmd->add_option("--fps", args->options.fps, "Frame rate")->capture_default_str();
  cmd->add_option("--path-length", args->options.path_length_m, "Metres walked")
      ->capture_default_str();
  cmd->add_option("--crf", args->options.crf, "HEVC quality (x265 CRF, lower = better)")
      ->capture_default_str();
  cmd->add_flag("--force", args->options.force, "Replace an existing output folder");
  cmd->callback([args]() {
    ValidateOptions(args->options, {{"frames", "--frames"},
                                    {"objects", "--objects"},
                                    {"layout", "--layout"},
                                    {"noise", "--noise"},
                                    {"color_size", "--width/--height"},
                                    {"depth_size", "--depth-width/--depth-height"},
                                    {"fps", "--fps"},
                                    {"path_length_m", "--path-length"}});
    const SynthResult r = WriteSynthCapture(args->out, args->options);
    char line[256];
    std::snprintf(line, sizeof(line),
                  "wrote %s: %d frames, %.2f m walked, odometry ATE %.1f cm, in %.0f s",
                  args->out.c_str(), args->options.frames, r.path_length_m,
                  100.0 * r.odometry_ate_m, r.seconds);
    LogInfo(line);
  });
}

}  // namespace scenelabel::cli

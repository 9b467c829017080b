#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "scenelabel/cli/commands.h"
#include "scenelabel/importers/importer.h"
#include "scenelabel/util/log.h"

namespace scenelabel::cli {

void AddImportCommand(CLI::App& app) {
  struct Args {
    std::vector<std::string> captures;
    std::string out;
    ImportOptions options;
    std::string intrinsics;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(
      "import",
      "Import raw captures (Stray Scanner, TUM RGB-D, Open3D/Redwood, 7-Scenes, a SUN RGB-D "
      "frame) into scene folders of a dataset");
  cmd->add_option("captures", args->captures, "Capture folders")->required();
  cmd->add_option("--out,-o", args->out, "Dataset folder (created if missing)")->required();
  cmd->add_option("--format", args->options.format, "auto|stray|tum|redwood|7scenes|sunrgbd")
      ->capture_default_str();
  cmd->add_option("--every", args->options.every, "Keep every N-th frame")->capture_default_str();
  cmd->add_option("--confidence", args->options.confidence,
                  "Stray: zero depth below this confidence (0, 1, 2)")
      ->capture_default_str();
  cmd->add_option("--width", args->options.width, "Resize colour to this width (with --height)");
  cmd->add_option("--height", args->options.height, "Resize colour to this height");
  cmd->add_option("--intrinsics", args->intrinsics,
                  "Intrinsics file overriding the capture's (JSON, camera_matrix.csv or 3x3 text)");
  cmd->add_option("--frame", args->options.frame,
                  "SUN RGB-D: the frame to import (its file stem; each frame is a scene)");
  cmd->add_option("--tum-preset", args->options.tum_preset, "TUM intrinsics preset: fr1|fr2|fr3");
  cmd->add_option("--jpeg-quality", args->options.jpeg_quality, "JPEG quality of colour images")
      ->capture_default_str();
  cmd->add_option("--fps", args->options.fps,
                  "Frame rate of old Stray odometry.csv files without timestamps")
      ->capture_default_str();
  cmd->add_flag("--no-poses", args->options.no_poses,
                "Ignore the capture's poses (ground truth is still kept in ground_truth/)");
  cmd->add_flag("--force", args->options.force, "Replace scenes that already exist");
  cmd->add_flag("--keep-annotations", args->options.keep_annotations,
                "With --force: keep the replaced scene's annotations.json (the user's boxes)");
  cmd->callback([args]() {
    args->options.intrinsics = args->intrinsics;
    ValidateOptions(args->options, {{"format", "--format"},
                                    {"every", "--every"},
                                    {"confidence", "--confidence"},
                                    {"size", "--width/--height"},
                                    {"jpeg_quality", "--jpeg-quality"},
                                    {"tum_preset", "--tum-preset"},
                                    {"fps", "--fps"}});
    for (const std::string& capture : args->captures) {
      const ImportResult result = ImportCapture(capture, args->out, args->options);
      if (result.skipped) continue;
      LogInfo("imported " + capture + " (" + result.format + ") -> " + result.scene.string() +
              ": " + std::to_string(result.num_frames) + " frames" +
              (result.has_color ? "" : ", depth only") + " in " +
              std::to_string(std::lround(result.seconds)) + " s");
    }
  });
}

}  // namespace scenelabel::cli

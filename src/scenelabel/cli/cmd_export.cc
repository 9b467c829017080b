#include <cstdio>
#include <memory>
#include <string>

#include "scenelabel/cli/commands.h"
#include "scenelabel/export/export.h"
#include "scenelabel/export/registry.h"
#include "scenelabel/util/error.h"
#include "scenelabel/util/log.h"
#include "scenelabel/util/text.h"

namespace scenelabel::cli {

void AddExportCommand(CLI::App& app) {
  struct Args {
    std::string dataset, format, out, val, scenes;
    ExportOptions options;
  };
  auto args = std::make_shared<Args>();
  ExportOptions& o = args->options;
  CLI::App* cmd = app.add_subcommand(
      "export",
      "Write a labelled dataset as COCO, YOLO (boxes, polygons, keypoints), BOP or semantic PNGs");
  cmd->add_option("dataset", args->dataset, "A dataset folder of labelled scenes, or one scene")
      ->required();
  std::string formats;
  for (const ExportFormatInfo& f : ExportFormats())
    formats += "\n  " + f.name + ": " + f.description;
  cmd->add_option("--format", args->format, "One of:" + formats)->required();
  cmd->add_option("--out", args->out, "Output folder (must be empty or absent)")->required();
  cmd->add_option("--scenes", args->scenes, "Export only these scenes, by folder name: a,b,...");
  cmd->add_option("--val", args->val, "Scenes for the val split, by folder name: a,b,...");
  cmd->add_option("--val-fraction", o.val_fraction, "Else put this fraction of the scenes in val")
      ->capture_default_str();
  cmd->add_option("--every", o.every, "Export every N-th labelled frame")->capture_default_str();
  cmd->add_option("--min-visible-fraction", o.min_visible_fraction,
                  "Leave out objects less visible than this")
      ->capture_default_str();
  cmd->add_flag("--overwrite", o.overwrite, "Replace a non-empty output folder");
  cmd->callback([args]() {
    ExportOptions options = args->options;
    options.format = args->format;
    options.out = args->out;
    if (!args->val.empty())
      for (const std::string& v : SplitFields(args->val, ',')) options.val_scenes.push_back(v);
    if (!args->scenes.empty())
      for (const std::string& v : SplitFields(args->scenes, ',')) options.scenes.push_back(v);
    const FlagNames flags = {{"format", "--format"},
                             {"out", "--out"},
                             {"every", "--every"},
                             {"val_fraction", "--val-fraction"},
                             {"min_visible_fraction", "--min-visible-fraction"},
                             {"val_scenes", "--val"},
                             {"scenes", "--scenes"}};
    ValidateOptions(options, flags);
    const ExportResult r =
        WithFlagNames(flags, [&] { return ExportLabelledDataset(args->dataset, options); });
    char line[512];
    std::snprintf(line, sizeof(line),
                  "exported %s: %d scenes, %d images, %lld objects (%lld below the visible "
                  "fraction, %d frames skipped by label) as %s in %.1f s -> %s",
                  args->dataset.c_str(), r.scenes, r.images, r.objects, r.skipped_objects,
                  r.skipped_frames, args->format.c_str(), r.seconds, args->out.c_str());
    LogInfo(line);
  });
}

}  // namespace scenelabel::cli

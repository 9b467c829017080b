// The batch's stages and its config file (batch.json): one section per stage with that command's
// own options, never shared across stages, plus what the stage's tasks may use (cpus, memory,
// time; a Slurm partition and extra sbatch arguments).
//
//   {
//     "integrate": {"options": {"voxel-size": 0.005}, "cpus": 2, "memory": "4G", "time":
//     "1:00:00"}, "label": {"options": {"every": 2, "no-refine": true}}, "export": {"options":
//     {"format": "coco"}}, "slurm": {"partition": "gpu", "throttle": 4, "sbatch_args":
//     ["--qos=normal"]}
//   }
#pragma once

#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace scenelabel {

enum class Stage { kImport, kIntegrate, kPropose, kLabel, kExport };

// Per-scene stages in order; export runs once over the dataset after them.
const std::vector<Stage>& SceneStages();
const std::vector<Stage>& AllStages();
const char* StageName(Stage stage);
std::optional<Stage> ParseStage(const std::string& name);

struct StageResources {
  int cpus = 2;                // threads of one task (the same on every engine)
  long long memory_mb = 4096;  // what one task may use
  int time_minutes = 120;      // Slurm time limit
  std::string partition;       // Slurm partition; empty = the cluster's default
  std::vector<std::string> sbatch_args;
};

struct StageConfig {
  // The command's options as command-line arguments: {"voxel-size": 0.005} -> --voxel-size 0.005,
  // true -> the bare flag, false -> left out, a list -> comma-separated.
  std::vector<std::string> args;
  StageResources resources;
};

struct BatchConfig {
  std::map<Stage, StageConfig> stages;  // every stage has one
  int throttle = 0;                     // Slurm: at most this many tasks of an array at once
  std::string text;                     // the file as read ("{}" for the defaults)

  const StageConfig& Of(Stage stage) const { return stages.at(stage); }
};

// The defaults: every stage with no options and the default resources.
BatchConfig DefaultBatchConfig();
// Reads and checks the file's structure (known stages, options of the right kinds, resources in
// range); the options themselves are checked by each command's own parser. Throws InputError
// naming the file and the entry.
BatchConfig ReadBatchConfig(const std::filesystem::path& path);
BatchConfig ParseBatchConfig(const std::string& text, const std::string& source);

// Command-line overrides of the config, "<section>.<key>=<value>" (integrate.cpus=4,
// label.options.every=2, slurm.partition=debug): the value is taken as JSON when it parses as
// JSON, else as a string. Returns the config text with them applied; throws InputError naming
// `option` for a malformed one.
std::string ApplyConfigOverrides(const std::string& text, const std::vector<std::string>& overrides,
                                 const std::string& option);

// "4G", "512M", "4096" (megabytes) -> megabytes; "1:30:00", "90" (minutes), "2-00:00:00" ->
// minutes. Nothing when malformed.
std::optional<long long> ParseMemoryMb(const std::string& text);
std::optional<int> ParseTimeMinutes(const std::string& text);

}  // namespace scenelabel

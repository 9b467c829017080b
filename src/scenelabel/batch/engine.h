// The engines that run a batch's tasks: `local` (child processes on this machine) and `slurm`
// (job arrays on a cluster). Both run every task as `scenelabel batch run-task`, so a task is
// the same wherever it runs.
#pragma once

#include <filesystem>
#include <set>
#include <string>
#include <vector>

#include "scenelabel/batch/batch.h"

namespace scenelabel {

struct BatchRun {
  BatchLayout layout{""};
  BatchConfig config;
  std::vector<BatchScene> scenes;  // the scenes to run (all, or those --scenes names)
  std::vector<int> scene_indices;  // their positions in .batch/scenes.json (the task indices)
  std::set<Stage> stages;          // the stages to run (default all)
  bool retry_failed = false;       // run only the tasks that failed (and what follows them)
  std::filesystem::path program;   // this scenelabel binary (absolute)
};

// The command line of `batch run-task` for a stage of a scene (by name; empty: the export, or a
// Slurm array task, which adds its --index), with --retry-failed when the run retries failures.
std::vector<std::string> RunTaskArgs(const BatchRun& run, Stage stage, const std::string& scene);

// The scenes' states, as `batch status` shows them and the engines decide on.
struct BatchStatus {
  std::vector<std::string> scenes;
  std::vector<std::map<Stage, TaskStatus>> tasks;  // per scene, the per-scene stages
  TaskStatus export_task;
};
BatchStatus ComputeBatchStatus(const BatchLayout& layout, const BatchConfig& config,
                               const std::vector<BatchScene>& scenes, const QueueStates* queue);
// The table of scene x stage with counts per state; `json` prints it as JSON instead.
std::string FormatBatchStatus(const BatchStatus& status);
std::string BatchStatusJson(const BatchStatus& status);
bool AnyFailed(const BatchStatus& status);

struct LocalEngineOptions {
  int cores = 0;            // 0 = this machine's
  long long memory_mb = 0;  // 0 = what the machine has available
};

// Runs the batch here: up to as many tasks at once as their cpus and memory fit in the machine,
// each a child process (in this process group; killed with this process) writing its log under
// .batch/tasks/. One progress line per finished task. Returns 0, or 3 when some task failed.
int RunLocalBatch(const BatchRun& run, const LocalEngineOptions& options);

struct SlurmEngineOptions {
  bool wait = false;     // block until every job is done, then exit like the local engine
  bool dry_run = false;  // write the sbatch scripts, submit nothing
  int throttle = -1;     // -1: the config's
};

// Submits one job array per stage (a task per scene; each stage's task waits for the same
// scene's previous one: aftercorr) and the export job after the label array. Prints the job ids.
int SubmitSlurmBatch(const BatchRun& run, const SlurmEngineOptions& options);
// The batch's tasks still in Slurm's queue (squeue), from the job ids the last submission kept.
QueueStates ReadSlurmQueue(const BatchLayout& layout, const std::vector<BatchScene>& scenes);
// Whether jobs of the dataset's last Slurm submission are still queued or running.
bool SlurmBatchActive(const BatchLayout& layout);

}  // namespace scenelabel

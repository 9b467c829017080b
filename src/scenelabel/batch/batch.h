// `scenelabel batch`: the pipeline over many scenes as resumable stages. Each stage of a scene is
// a task, a pure function of its inputs: on success it leaves a stamp in the scene
// (<scene>/.stamps/<stage>.json) with the fingerprint of those inputs, and a rerun skips tasks
// whose stamp matches. This header holds what every engine shares: the scene list, each task's
// inputs, state and arguments, and RunTask (what `scenelabel batch run-task` does).
#pragma once

#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "scenelabel/batch/config.h"
#include "scenelabel/batch/fingerprint.h"
#include "scenelabel/batch/stamp.h"
#include "scenelabel/io/scene_layout.h"

namespace scenelabel {

struct BatchScene {
  std::string name;
  std::filesystem::path capture;  // absolute; empty when the scene was in the dataset already
};

// The scenes for `inputs`: capture folders are imported into `dataset` (named after their
// folder); the dataset folder itself stands for the scenes it holds. With no inputs, the scenes
// the dataset's last batch recorded, else those it holds. Throws InputError for an input that is
// neither, or two captures with one name.
std::vector<BatchScene> CollectBatchScenes(const std::vector<std::filesystem::path>& inputs,
                                           const std::filesystem::path& dataset);
std::vector<BatchScene> ReadBatchScenes(const BatchLayout& layout);  // empty when none
void WriteBatchScenes(const BatchLayout& layout, const std::vector<BatchScene>& scenes);

enum class TaskState { kDone, kStale, kFailed, kRunning, kQueued, kPending, kAwaiting, kNone };
const char* TaskStateName(TaskState state);  // "done", "stale", ..., "awaiting annotation", "-"

struct TaskStatus {
  TaskState state = TaskState::kPending;
  std::string detail;       // the error's first line, the Slurm job, why it is stale ...
  std::string fingerprint;  // of the inputs now; empty when they are not there yet
  std::optional<Stamp> stamp;
  bool interrupted = false;  // failed without a result: killed or crashed (a rerun redoes it)
};

// Slurm's view of the batch's tasks: "<stage>:<scene>" (or "export") -> the squeue state of its
// job (PENDING, RUNNING, ...), for the tasks still in the queue.
using QueueStates = std::map<std::string, std::string>;

// What one stage of a scene needs, knows and does.
class SceneTask {
 public:
  SceneTask(const BatchLayout& layout, const BatchConfig& config, const BatchScene& scene,
            Stage stage);

  const BatchLayout& layout() const { return layout_; }
  const BatchScene& scene() const { return scene_; }
  Stage stage() const { return stage_; }
  SceneLayout scene_layout() const { return SceneLayout(layout_.dataset / scene_.name); }
  // The command line of the stage (without the program name): the command, its scene, what
  // batch sets and the config's options.
  std::vector<std::string> CommandArgs() const;
  // The fingerprint of the inputs, or nothing when they are not there yet (not imported ...).
  std::optional<std::string> InputFingerprint(FileHashCache* cache) const;
  // label only: the scene has no boxes to label yet.
  bool AwaitingAnnotation() const;
  TaskStatus Status(FileHashCache* cache, const QueueStates* queue) const;

 private:
  BatchLayout layout_;
  const BatchConfig& config_;
  BatchScene scene_;
  Stage stage_;
};

// The export over the dataset's labelled scenes (those whose label stamp is current).
class ExportTask {
 public:
  ExportTask(const BatchLayout& layout, const BatchConfig& config,
             const std::vector<BatchScene>& scenes);
  const BatchLayout& layout() const { return layout_; }
  const std::vector<BatchScene>& scenes() const { return scenes_; }
  // The scenes whose label stage is done (each hashed through its own cache).
  std::vector<std::string> LabelledScenes() const;
  std::vector<std::string> CommandArgs(const std::vector<std::string>& labelled) const;
  std::string InputFingerprint(const std::vector<std::string>& labelled) const;
  TaskStatus Status(const QueueStates* queue) const;
  std::filesystem::path Out() const;

 private:
  BatchLayout layout_;
  const BatchConfig& config_;
  std::vector<BatchScene> scenes_;
};

// Runs `scenelabel <args...>` in this process (the CLI's own commands); throws what they throw.
using StageCommand = std::function<void(const std::vector<std::string>& args)>;

// One task, as `batch run-task` runs it on any engine: skips it when its stamp matches, records
// it as running, runs the stage's command, then writes the stamp (or the failure with its first
// line). Returns the exit status: 0 done or up to date (or awaiting annotation), 2 bad input,
// 1 other errors.
// A task that failed on the same inputs before is not run again (its exit status is returned)
// unless `retry_failed`.
int RunSceneTask(const SceneTask& task, const StageCommand& run, bool retry_failed);
int RunExportTask(const ExportTask& task, const StageCommand& run);

// Removes what killed runs left: staged `.partial-*` and replaced `.old-*` folders in the dataset
// and its scenes, and running records whose process is gone. Only under the batch lock.
void CleanLeftovers(const BatchLayout& layout, const std::vector<BatchScene>& scenes);

// Holds <dataset>/.batch/lock (flock) while it lives; throws InputError naming the lock and who
// holds it when another batch runs on the dataset.
class BatchLock {
 public:
  explicit BatchLock(const BatchLayout& layout);
  ~BatchLock();
  BatchLock(const BatchLock&) = delete;
  BatchLock& operator=(const BatchLock&) = delete;

 private:
  int fd_ = -1;
};

}  // namespace scenelabel

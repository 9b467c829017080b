// What `scenelabel batch run-task` does with one task, the batch lock and the clean-up of what
// killed runs left behind.
#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>

#include "scenelabel/batch/batch.h"
#include "scenelabel/batch/fingerprint.h"
#include "scenelabel/util/error.h"
#include "scenelabel/util/fs.h"
#include "scenelabel/util/log.h"
#include "scenelabel/util/text.h"

namespace scenelabel {
namespace fs = std::filesystem;
namespace {

std::string FirstLine(const std::string& text) {
  const size_t end = text.find('\n');
  return end == std::string::npos ? text : text.substr(0, end);
}

// The bookkeeping around one task: running record, then a stamp or a failure.
class TaskRecord {
 public:
  TaskRecord(const BatchLayout& layout, std::string task_dir_name, std::string stage,
             fs::path stamp, std::string fingerprint)
      : layout_(layout),
        name_(std::move(task_dir_name)),
        stage_(std::move(stage)),
        stamp_(std::move(stamp)),
        fingerprint_(std::move(fingerprint)),
        start_(std::chrono::steady_clock::now()) {
    WriteTaskRunning(
        layout_.TaskRunning(name_, stage_),
        {static_cast<long long>(::getpid()), HostName(), SlurmJobOfThisProcess(), UtcNow()});
  }
  ~TaskRecord() {
    std::error_code ec;
    fs::remove(layout_.TaskRunning(name_, stage_), ec);
  }
  TaskRecord(const TaskRecord&) = delete;
  TaskRecord& operator=(const TaskRecord&) = delete;

  void Succeeded() {
    Stamp s;
    s.stage = stage_;
    s.fingerprint = fingerprint_;
    s.version = VersionText();
    s.time = UtcNow();
    s.host = HostName();
    s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    s.job = SlurmJobOfThisProcess();
    WriteStamp(stamp_, s);
    std::error_code ec;
    fs::remove(layout_.TaskFailed(name_, stage_), ec);
  }
  int Failed(const std::string& error, int exit_code) {
    WriteTaskFailure(
        layout_.TaskFailed(name_, stage_),
        {FirstLine(error), fingerprint_, exit_code, UtcNow(), HostName(), SlurmJobOfThisProcess()});
    std::fprintf(stderr, "scenelabel: error: %s\n", error.c_str());
    return exit_code;
  }

 private:
  BatchLayout layout_;
  std::string name_, stage_;
  fs::path stamp_;
  std::string fingerprint_;
  std::chrono::steady_clock::time_point start_;
};

// Runs the command under the record: the stamp on success, else the failure (exit 2 for bad
// input, 1 for anything else).
int RunRecorded(TaskRecord* record, const StageCommand& run, const std::vector<std::string>& args) {
  try {
    run(args);
  } catch (const InputError& e) {
    return record->Failed(e.what(), 2);
  } catch (const std::exception& e) {
    return record->Failed(e.what(), 1);
  }
  record->Succeeded();
  return 0;
}

}  // namespace

int RunSceneTask(const SceneTask& task, const StageCommand& run, bool retry_failed) {
  const BatchScene& scene = task.scene();
  const std::string stage = StageName(task.stage());
  const BatchLayout& layout = task.layout();
  FileHashCache cache(layout.HashCache(scene.name));
  const TaskStatus status = task.Status(&cache, nullptr);
  cache.Save();
  const std::string what = scene.name + ": " + stage;
  switch (status.state) {
    case TaskState::kNone:
    case TaskState::kDone:
      LogInfo(what + " is up to date" + (status.detail.empty() ? "" : " (" + status.detail + ")"));
      return 0;
    case TaskState::kAwaiting:
      LogInfo(scene.name + ": awaiting annotation (no boxes in annotations.json yet)");
      return 0;
    case TaskState::kRunning:
    case TaskState::kQueued:
      std::fprintf(stderr, "scenelabel: error: %s runs elsewhere (%s)\n", what.c_str(),
                   status.detail.c_str());
      return 1;
    case TaskState::kFailed:
      if (status.interrupted || retry_failed) break;
      std::fprintf(stderr,
                   "scenelabel: error: %s failed before on the same inputs (--retry-failed runs "
                   "it again): %s\n",
                   what.c_str(), status.detail.c_str());
      return 2;
    case TaskState::kStale:
    case TaskState::kPending:
      break;
  }
  if (status.fingerprint.empty()) {
    std::fprintf(stderr,
                 "scenelabel: error: %s: its inputs are not there (run the stages before it)\n",
                 what.c_str());
    return 2;
  }
  CreateDirectories(layout.TaskDir(scene.name));
  TaskRecord record(layout, scene.name, stage, task.scene_layout().Stamp(stage),
                    status.fingerprint);
  return RunRecorded(&record, run, task.CommandArgs());
}

int RunExportTask(const ExportTask& task, const StageCommand& run) {
  const BatchLayout& layout = task.layout();
  const std::vector<std::string> labelled = task.LabelledScenes();
  if (labelled.empty()) {
    LogInfo("export: no scene is labelled yet, nothing to export");
    return 0;
  }
  std::string left_out;
  for (const BatchScene& s : task.scenes()) {
    if (std::find(labelled.begin(), labelled.end(), s.name) == labelled.end())
      left_out += (left_out.empty() ? "" : ", ") + s.name;
  }
  LogInfo("export: " + std::to_string(labelled.size()) + " labelled scenes" +
          (left_out.empty() ? "" : "; left out, without current labels: " + left_out));
  const std::string fingerprint = task.InputFingerprint(labelled);
  const auto stamp = ReadStamp(layout.ExportStamp());
  if (stamp && stamp->fingerprint == fingerprint) {
    LogInfo("export is up to date (" + stamp->time + ")");
    return 0;
  }
  CreateDirectories(layout.TaskDir(BatchLayout::kDatasetTask));
  TaskRecord record(layout, BatchLayout::kDatasetTask, "export", layout.ExportStamp(), fingerprint);
  return RunRecorded(&record, run, task.CommandArgs(labelled));
}

namespace {

// A hidden folder a StagedDir left: ".<name>.partial-<suffix>" or ".<name>.old-<suffix>".
bool IsStagingLeftover(const fs::path& p) {
  const std::string name = p.filename().string();
  return name.rfind('.', 0) == 0 &&
         (name.find(".partial-") != std::string::npos || name.find(".old-") != std::string::npos);
}

void RemoveLeftoversIn(const fs::path& dir) {
  if (!fs::is_directory(dir)) return;
  std::vector<fs::path> doomed;
  for (const auto& entry : fs::directory_iterator(dir))
    if (entry.is_directory() && IsStagingLeftover(entry.path())) doomed.push_back(entry.path());
  for (const fs::path& p : doomed) {
    std::error_code ec;
    fs::remove_all(p, ec);
    if (!ec) LogInfo("batch: removed " + p.string() + " (left by a killed run)");
  }
}

}  // namespace

void CleanLeftovers(const BatchLayout& layout, const std::vector<BatchScene>& scenes) {
  RemoveLeftoversIn(layout.dataset);
  for (const BatchScene& scene : scenes) {
    RemoveLeftoversIn(layout.dataset / scene.name);
    for (Stage stage : SceneStages()) {
      const fs::path running = layout.TaskRunning(scene.name, StageName(stage));
      const auto record = ReadTaskRunning(running);
      // Our own host's tasks whose process is gone; Slurm's are judged by its queue.
      if (record && record->host == HostName() && record->job.empty() &&
          !ProcessAlive(record->pid)) {
        std::error_code ec;
        fs::remove(running, ec);
      }
    }
  }
}

BatchLock::BatchLock(const BatchLayout& layout) {
  CreateDirectories(layout.Root());
  const fs::path path = layout.Lock();
  fd_ = ::open(path.c_str(), O_CREAT | O_RDWR | O_CLOEXEC, 0644);
  if (fd_ < 0) throw InputError(path.string(), "", "cannot be opened");
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    const std::string holder(Trim(ReadTextFile(path)));
    ::close(fd_);
    fd_ = -1;
    throw InputError(path.string(), "",
                     "another batch is running on this dataset (" +
                         (holder.empty() ? std::string("unknown process") : holder) +
                         "); wait for it, or see `scenelabel batch status`");
  }
  const std::string holder =
      "pid " + std::to_string(::getpid()) + " on " + HostName() + " since " + UtcNow() + "\n";
  if (::ftruncate(fd_, 0) != 0 || ::pwrite(fd_, holder.data(), holder.size(), 0) < 0) {
    // The lock holds without the note; the message then names no holder.
  }
}

BatchLock::~BatchLock() {
  if (fd_ >= 0) ::close(fd_);  // releases the flock
}

}  // namespace scenelabel

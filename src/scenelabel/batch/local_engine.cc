// The local engine: the batch's tasks as child processes on this machine, as many at once as
// their cpus and memory fit in it.
#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <thread>

#include "scenelabel/batch/engine.h"
#include "scenelabel/util/error.h"
#include "scenelabel/util/fs.h"
#include "scenelabel/util/log.h"

namespace scenelabel {
namespace fs = std::filesystem;

std::vector<std::string> RunTaskArgs(const BatchRun& run, Stage stage, const std::string& scene) {
  std::vector<std::string> args = {run.program.string(),        "batch",   "run-task",
                                   run.layout.dataset.string(), "--stage", StageName(stage)};
  if (!scene.empty()) {
    args.push_back("--scene");
    args.push_back(scene);
  }
  if (run.retry_failed) args.push_back("--retry-failed");
  return args;
}

namespace {

long long AvailableMemoryMb() {
  std::ifstream in("/proc/meminfo");
  std::string key;
  long long kb = 0;
  std::string unit;
  while (in >> key >> kb >> unit)
    if (key == "MemAvailable:") return kb / 1024;
  return 1LL << 20;
}

// Starts `args` as a child in this process group, its output into `log`, killed when we die.
pid_t SpawnTask(const std::vector<std::string>& args, const fs::path& log) {
  const pid_t parent = ::getpid();
  const pid_t pid = ::fork();
  if (pid < 0) throw InputError("fork", "", std::strerror(errno));
  if (pid > 0) return pid;
  ::prctl(PR_SET_PDEATHSIG, SIGKILL);
  if (::getppid() != parent) ::_exit(127);  // the runner died before prctl
  const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd >= 0) {
    ::dup2(fd, 1);
    ::dup2(fd, 2);
  }
  const int null = ::open("/dev/null", O_RDONLY);
  if (null >= 0) ::dup2(null, 0);
  std::vector<char*> argv;
  argv.reserve(args.size() + 1);
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  ::execv(argv[0], argv.data());
  std::fprintf(stderr, "scenelabel: error: cannot run %s: %s\n", argv[0], std::strerror(errno));
  ::_exit(127);
}

class LocalScheduler {
 public:
  LocalScheduler(const BatchRun& run, const LocalEngineOptions& options)
      : run_(run),
        cores_(options.cores > 0
                   ? options.cores
                   : std::max(1, static_cast<int>(std::thread::hardware_concurrency()))),
        memory_mb_(options.memory_mb > 0 ? options.memory_mb : AvailableMemoryMb()),
        next_(run.scenes.size(), 0) {}

  int Run() {
    LogInfo("batch: " + std::to_string(run_.scenes.size()) + " scenes on " +
            std::to_string(cores_) + " cores, " + std::to_string(memory_mb_) + " MB");
    for (size_t i = 0; i < run_.scenes.size(); ++i) Advance(static_cast<int>(i));
    while (!ready_.empty() || !children_.empty()) {
      LaunchWhatFits();
      if (!children_.empty()) Reap();
    }
    if (run_.stages.count(Stage::kExport)) RunExport();
    const BatchStatus status = ComputeBatchStatus(run_.layout, run_.config, run_.scenes, nullptr);
    std::fputs(FormatBatchStatus(status).c_str(), stdout);
    return AnyFailed(status) ? 3 : 0;
  }

 private:
  struct Child {
    int scene = -1;  // -1: the export
    Stage stage = Stage::kImport;
    int cpus = 1;
    long long memory_mb = 0;
    std::string fingerprint;
    std::chrono::steady_clock::time_point start;
  };

  enum class Next { kSkip, kRun, kStop };

  // What to do with a stage of scene i in this state.
  Next Decide(int i, Stage stage, const TaskStatus& status) const {
    if (status.state == TaskState::kDone || status.state == TaskState::kNone) return Next::kSkip;
    if (!run_.stages.count(stage)) return status.fingerprint.empty() ? Next::kStop : Next::kSkip;
    if (status.fingerprint.empty() || status.state == TaskState::kAwaiting ||
        status.state == TaskState::kRunning || status.state == TaskState::kQueued)
      return Next::kStop;
    const bool failed = status.state == TaskState::kFailed;
    if (run_.retry_failed) return failed || retried_.count(i) ? Next::kRun : Next::kStop;
    return failed && !status.interrupted ? Next::kStop : Next::kRun;
  }

  // Moves scene i on to its next stage with work and queues it; a scene stops at a failure,
  // awaiting annotation, or inputs that are not there.
  void Advance(int i) {
    const std::vector<Stage>& stages = SceneStages();
    FileHashCache cache(run_.layout.HashCache(run_.scenes[i].name));
    for (; next_[i] < stages.size(); ++next_[i]) {
      const Stage stage = stages[next_[i]];
      const TaskStatus status =
          SceneTask(run_.layout, run_.config, run_.scenes[i], stage).Status(&cache, nullptr);
      const Next next = Decide(i, stage, status);
      if (next == Next::kSkip) continue;
      if (next == Next::kRun) {
        const StageResources& r = run_.config.Of(stage).resources;
        ready_.push_back({i, stage, r.cpus, r.memory_mb, status.fingerprint, {}});
      }
      break;
    }
    cache.Save();
  }

  void LaunchWhatFits() {
    while (!ready_.empty()) {
      Child c = ready_.front();
      const int cpus = std::min(c.cpus, cores_);
      const bool fits = children_.empty() ||
                        (used_cpus_ + cpus <= cores_ && used_memory_ + c.memory_mb <= memory_mb_);
      if (!fits) return;
      ready_.erase(ready_.begin());
      const std::string scene =
          c.scene >= 0 ? run_.scenes[c.scene].name : BatchLayout::kDatasetTask;
      CreateDirectories(run_.layout.TaskDir(scene));
      c.start = std::chrono::steady_clock::now();
      c.cpus = cpus;
      const pid_t pid = SpawnTask(RunTaskArgs(run_, c.stage, c.scene >= 0 ? scene : ""),
                                  run_.layout.TaskLog(scene, StageName(c.stage)));
      used_cpus_ += c.cpus;
      used_memory_ += c.memory_mb;
      children_[pid] = c;
    }
  }

  // Waits for one child; records a crash the child could not record itself.
  void Reap() {
    int wstatus = 0;
    const pid_t pid = ::waitpid(-1, &wstatus, 0);
    if (pid < 0) {
      if (errno == EINTR) return;
      throw InputError("waitpid", "", std::strerror(errno));
    }
    const auto it = children_.find(pid);
    if (it == children_.end()) return;
    const Child c = it->second;
    children_.erase(it);
    used_cpus_ -= c.cpus;
    used_memory_ -= c.memory_mb;
    const std::string scene = c.scene >= 0 ? run_.scenes[c.scene].name : BatchLayout::kDatasetTask;
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - c.start).count();
    const bool ok = WIFEXITED(wstatus) && WEXITSTATUS(wstatus) == 0;
    if (WIFSIGNALED(wstatus)) {
      WriteTaskFailure(run_.layout.TaskFailed(scene, StageName(c.stage)),
                       {"killed by signal " + std::to_string(WTERMSIG(wstatus)) + " (" +
                            strsignal(WTERMSIG(wstatus)) + "); see " +
                            run_.layout.TaskLog(scene, StageName(c.stage)).string(),
                        c.fingerprint, 128 + WTERMSIG(wstatus), UtcNow(), HostName(), ""});
      std::error_code ec;
      fs::remove(run_.layout.TaskRunning(scene, StageName(c.stage)), ec);
    }
    Report(scene, c.stage, ok, seconds);
    if (c.scene < 0) return;
    if (ok) {
      retried_.insert(c.scene);
      ++next_[c.scene];
      Advance(c.scene);
    }
  }

  void Report(const std::string& scene, Stage stage, bool ok, double seconds) {
    int& done = done_[stage];
    int& failed = failed_[stage];
    (ok ? done : failed) += 1;
    int running = 0;
    for (const auto& [pid, c] : children_) running += c.stage == stage;
    char line[512];
    std::snprintf(line, sizeof(line), "batch: %-9s %s %s in %.1f s (%d ran, %d failed, %d running)",
                  StageName(stage), scene.c_str(), ok ? "done" : "FAILED", seconds, done, failed,
                  running);
    LogInfo(line);
  }

  void RunExport() {
    const ExportTask task(run_.layout, run_.config, run_.scenes);
    const TaskStatus status = task.Status(nullptr);
    if (status.state == TaskState::kDone || status.state == TaskState::kNone) return;
    if (status.state == TaskState::kFailed && !status.interrupted && !run_.retry_failed) return;
    ready_.push_back({-1,
                      Stage::kExport,
                      run_.config.Of(Stage::kExport).resources.cpus,
                      run_.config.Of(Stage::kExport).resources.memory_mb,
                      status.fingerprint,
                      {}});
    LaunchWhatFits();
    while (!children_.empty()) Reap();
  }

  const BatchRun& run_;
  int cores_;
  long long memory_mb_;
  std::vector<size_t> next_;  // per scene: index into SceneStages() of the stage looked at
  std::set<int> retried_;     // scenes with a task that succeeded in this batch (--retry-failed)
  std::vector<Child> ready_;
  std::map<pid_t, Child> children_;
  int used_cpus_ = 0;
  long long used_memory_ = 0;
  std::map<Stage, int> done_, failed_;
};

}  // namespace

int RunLocalBatch(const BatchRun& run, const LocalEngineOptions& options) {
  return LocalScheduler(run, options).Run();
}

}  // namespace scenelabel

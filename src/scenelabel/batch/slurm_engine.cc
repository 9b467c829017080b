// The Slurm engine: one job array per stage (task i = scene i of .batch/scenes.json), each task
// `scenelabel batch run-task`; a stage's task i waits for the previous stage's task i
// (aftercorr), the export for the whole label array (afterany). The job ids are kept in
// .batch/slurm/jobs.json for `status`, which reads squeue (no accounting database needed).
#include <sys/wait.h>

#include <chrono>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <thread>

#include "scenelabel/batch/engine.h"
#include "scenelabel/util/error.h"
#include "scenelabel/util/fs.h"
#include "scenelabel/util/log.h"
#include "scenelabel/util/text.h"

namespace scenelabel {
namespace fs = std::filesystem;
namespace {

std::string ShellQuote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

struct CommandOutput {
  int status = -1;
  std::string out;
};

// Runs a shell command line, returning its exit status and stdout.
CommandOutput Capture(const std::string& command) {
  CommandOutput r;
  std::FILE* pipe = ::popen((command + " 2>&1").c_str(), "r");
  if (!pipe) return r;
  char buffer[4096];
  size_t n = 0;
  while ((n = std::fread(buffer, 1, sizeof(buffer), pipe)) > 0) r.out.append(buffer, n);
  const int status = ::pclose(pipe);
  r.status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

// "0-11" for all of 12 scenes, "1,4,7" for some: the same task ids in every stage's array, so
// that aftercorr pairs each scene's tasks.
std::string ArraySpec(const std::vector<int>& indices) {
  bool contiguous = true;
  for (size_t i = 0; i < indices.size(); ++i)
    contiguous = contiguous && indices[i] == static_cast<int>(i);
  if (contiguous) return "0-" + std::to_string(indices.size() - 1);
  std::string spec;
  for (int i : indices) spec += (spec.empty() ? "" : ",") + std::to_string(i);
  return spec;
}

std::string SbatchScript(const BatchRun& run, Stage stage, int throttle) {
  const StageResources& r = run.config.Of(stage).resources;
  const std::string name = StageName(stage);
  const fs::path logs = run.layout.SlurmDir() / "logs";
  std::string s = "#!/bin/bash\n# Written by scenelabel batch: one task per scene of " +
                  run.layout.Scenes().string() + ".\n";
  s += "#SBATCH --job-name=scenelabel-" + name + "\n";
  if (stage != Stage::kExport) {
    s += "#SBATCH --array=" + ArraySpec(run.scene_indices) +
         (throttle > 0 ? "%" + std::to_string(throttle) : "") + "\n";
    s += "#SBATCH --output=" + (logs / (name + "-%a.out")).string() + "\n";
  } else {
    s += "#SBATCH --output=" + (logs / "export.out").string() + "\n";
  }
  s += "#SBATCH --cpus-per-task=" + std::to_string(r.cpus) + "\n";
  s += "#SBATCH --mem=" + std::to_string(r.memory_mb) + "M\n";
  s += "#SBATCH --time=" + std::to_string(r.time_minutes) + "\n";
  if (!r.partition.empty()) s += "#SBATCH --partition=" + r.partition + "\n";
  for (const std::string& a : r.sbatch_args) s += "#SBATCH " + a + "\n";
  std::string command;
  for (const std::string& a : RunTaskArgs(run, stage, "")) command += ShellQuote(a) + " ";
  if (stage != Stage::kExport) command += "--index \"$SLURM_ARRAY_TASK_ID\"";
  return s + "exec " + command + "\n";
}

// sbatch --parsable: "<id>" or "<id>;<cluster>".
std::string Submit(const fs::path& script, const std::string& dependency) {
  std::string command = "sbatch --parsable --kill-on-invalid-dep=yes";
  if (!dependency.empty()) command += " --dependency=" + dependency;
  command += " " + ShellQuote(script.string());
  const CommandOutput r = Capture(command);
  std::string id(Trim(r.out.substr(0, r.out.find(';'))));
  if (r.status != 0 || id.empty() || !ParseInt(id))
    throw InputError(script.string(), "", "sbatch failed: " + std::string(Trim(r.out)));
  return id;
}

nlohmann::json ReadJobs(const BatchLayout& layout) {
  if (!fs::exists(layout.SlurmJobs())) return nlohmann::json::object();
  try {
    return nlohmann::json::parse(ReadTextFile(layout.SlurmJobs()));
  } catch (const std::exception&) {
    return nlohmann::json::object();
  }
}

// squeue's lines "<job id>|<array task id>|<state>" for the given jobs (none when all are gone).
std::vector<std::vector<std::string>> QueueLines(const std::vector<std::string>& ids) {
  std::vector<std::vector<std::string>> lines;
  if (ids.empty()) return lines;
  std::string list;
  for (const std::string& id : ids) list += (list.empty() ? "" : ",") + id;
  const CommandOutput r = Capture(
      "squeue -h -r -t PENDING,RUNNING,CONFIGURING,COMPLETING,SUSPENDED -o '%F|%K|%T' -j " + list);
  if (r.status != 0) return lines;  // "Invalid job id": they all left the queue
  for (const std::string& line : SplitLines(r.out)) {
    const std::vector<std::string> f = SplitFields(line, '|');
    if (f.size() == 3) lines.push_back(f);
  }
  return lines;
}

std::vector<std::string> JobIds(const nlohmann::json& jobs) {
  std::vector<std::string> ids;
  if (jobs.contains("jobs"))
    for (const auto& [stage, id] : jobs["jobs"].items()) ids.push_back(id.get<std::string>());
  return ids;
}

}  // namespace

bool SlurmBatchActive(const BatchLayout& layout) {
  return !QueueLines(JobIds(ReadJobs(layout))).empty();
}

QueueStates ReadSlurmQueue(const BatchLayout& layout, const std::vector<BatchScene>& scenes) {
  QueueStates states;
  const nlohmann::json jobs = ReadJobs(layout);
  std::map<std::string, std::string> stage_of_job;
  if (jobs.contains("jobs"))
    for (const auto& [stage, id] : jobs["jobs"].items())
      stage_of_job[id.get<std::string>()] = stage;
  for (const std::vector<std::string>& f : QueueLines(JobIds(jobs))) {
    const auto stage = stage_of_job.find(f[0]);
    if (stage == stage_of_job.end()) continue;
    if (stage->second == "export") {
      states["export"] = f[2];
      continue;
    }
    const auto index = ParseInt(f[1]);
    if (index && *index >= 0 && *index < static_cast<long long>(scenes.size()))
      states[stage->second + ":" + scenes[*index].name] = f[2];
  }
  return states;
}

int SubmitSlurmBatch(const BatchRun& run, const SlurmEngineOptions& options) {
  const int throttle = options.throttle >= 0 ? options.throttle : run.config.throttle;
  CreateDirectories(run.layout.SlurmDir() / "logs");
  nlohmann::json ids = nlohmann::json::object();
  std::string previous;  // the job the next array's tasks wait for, task by task
  std::string summary;
  for (Stage stage : AllStages()) {
    if (!run.stages.count(stage)) continue;
    const fs::path script = run.layout.SlurmScript(StageName(stage));
    WriteFileAtomic(script, SbatchScript(run, stage, throttle));
    if (options.dry_run) {
      summary += std::string(summary.empty() ? "" : ", ") + script.string();
      continue;
    }
    const std::string dependency =
        previous.empty() ? "" : (stage == Stage::kExport ? "afterany:" : "aftercorr:") + previous;
    const std::string id = Submit(script, dependency);
    ids[StageName(stage)] = id;
    previous = id;
    summary += std::string(summary.empty() ? "" : ", ") + StageName(stage) + " " + id;
  }
  if (options.dry_run) {
    std::printf("batch: wrote %s (not submitted)\n", summary.c_str());
    return 0;
  }
  WriteFileAtomic(run.layout.SlurmJobs(),
                  nlohmann::json{{"jobs", ids}, {"submitted", UtcNow()}}.dump(2) + "\n");
  std::printf("batch: submitted %s\n", summary.c_str());
  std::fflush(stdout);
  if (!options.wait) return 0;
  while (SlurmBatchActive(run.layout)) std::this_thread::sleep_for(std::chrono::seconds(2));
  const BatchStatus status = ComputeBatchStatus(run.layout, run.config, run.scenes, nullptr);
  std::fputs(FormatBatchStatus(status).c_str(), stdout);
  return AnyFailed(status) ? 3 : 0;
}

}  // namespace scenelabel

// `scenelabel batch`: the pipeline over many scenes (batch/), with `batch status` and the
// `batch run-task` every engine runs.
#include <fcntl.h>
#include <tbb/global_control.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "scenelabel/batch/engine.h"
#include "scenelabel/cli/commands.h"
#include "scenelabel/util/error.h"
#include "scenelabel/util/fs.h"
#include "scenelabel/util/log.h"
#include "scenelabel/util/text.h"

namespace scenelabel::cli {
namespace fs = std::filesystem;
namespace {

std::vector<char*> Argv(std::vector<std::string>& args) {
  std::vector<char*> argv;
  argv.reserve(args.size() + 1);
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  return argv;
}

// Runs `scenelabel <args...>` in this process: the commands' own parsers and callbacks.
void RunCommandHere(const std::vector<std::string>& command) {
  CLI::App app{"scenelabel"};
  app.require_subcommand(1);
  AddAllCommands(app);
  std::vector<std::string> args = {"scenelabel"};
  args.insert(args.end(), command.begin(), command.end());
  std::vector<char*> argv = Argv(args);
  try {
    app.parse(static_cast<int>(args.size()), argv.data());
  } catch (const CLI::ParseError& e) {
    throw InputError("batch config", command.empty() ? "" : command[0], e.what());
  }
}

// Checks each stage's options with the stage's own command-line parser, without running it.
// Thrown once a command line is parsed and checked, before the command would run.
struct Parsed {};

void CheckStageOptions(const BatchConfig& config, const fs::path& source) {
  for (Stage stage : AllStages()) {
    CLI::App app{"scenelabel"};
    AddAllCommands(app);
    // The root's parse-complete callback runs after every value is converted and checked and
    // before any subcommand's callback (which must stay: it owns the values the options fill).
    app.parse_complete_callback([] { throw Parsed{}; });
    std::vector<std::string> args = {"scenelabel", StageName(stage), "/nonexistent/x"};
    if (stage == Stage::kImport) args.insert(args.end(), {"--out", "/nonexistent/y"});
    if (stage == Stage::kExport) args.insert(args.end(), {"--format", "coco", "--out", "/n/z"});
    const std::vector<std::string>& extra = config.Of(stage).args;
    args.insert(args.end(), extra.begin(), extra.end());
    std::vector<char*> argv = Argv(args);
    try {
      app.parse(static_cast<int>(args.size()), argv.data());
    } catch (const Parsed&) {
      continue;
    } catch (const CLI::ParseError& e) {
      throw InputError(source.string(), StageName(stage), e.what());
    }
    SL_CHECK_MSG(false, "the command ran while its options were only being checked");
  }
}

std::set<Stage> ParseStages(const std::string& text) {
  std::set<Stage> stages;
  if (text.empty()) return {AllStages().begin(), AllStages().end()};
  for (const std::string& name : SplitFields(text, ',')) {
    const auto stage = ParseStage(std::string(Trim(name)));
    if (!stage)
      throw InputError("--stages", "",
                       "expected import, integrate, label or export, got '" + name + "'");
    stages.insert(*stage);
  }
  return stages;
}

// The config for a run: --config, else <dataset>/batch.json, else the last batch's, else the
// defaults; then the --set overrides.
BatchConfig ChooseConfig(const std::string& option, const std::vector<std::string>& overrides,
                         const BatchLayout& layout, fs::path* source) {
  *source = !option.empty()                             ? fs::path(option)
            : fs::exists(layout.dataset / "batch.json") ? layout.dataset / "batch.json"
            : fs::exists(layout.Config())               ? layout.Config()
                                                        : fs::path();
  if (!source->empty() && !fs::is_regular_file(*source))
    throw InputError(source->string(), "", "file not found");
  const std::string text = source->empty() ? "{}" : ReadTextFile(*source);
  if (source->empty()) *source = "--set";
  return ParseBatchConfig(ApplyConfigOverrides(text, overrides, "--set"), source->string());
}

BatchConfig RecordedConfig(const BatchLayout& layout) {
  return fs::exists(layout.Config()) ? ReadBatchConfig(layout.Config()) : DefaultBatchConfig();
}

std::vector<BatchScene> OnlyScenes(std::vector<BatchScene> scenes, const std::string& names) {
  if (names.empty()) return scenes;
  std::vector<BatchScene> chosen;
  for (const std::string& n : SplitFields(names, ',')) {
    const std::string name(Trim(n));
    bool found = false;
    for (const BatchScene& s : scenes) {
      if (s.name != name) continue;
      chosen.push_back(s);
      found = true;
    }
    if (!found) throw InputError("--scenes", "", "no scene named '" + name + "' in the batch");
  }
  return chosen;
}

fs::path ThisProgram() {
  std::error_code ec;
  fs::path self = fs::read_symlink("/proc/self/exe", ec);
  if (ec) throw InputError("/proc/self/exe", "", "cannot find the scenelabel binary");
  return self;
}

struct RunArgs {
  std::vector<std::string> inputs;
  std::string out, config, stages, scenes, engine = "local", memory;
  std::vector<std::string> overrides;
  bool retry_failed = false, wait = false, dry_run = false;
  int throttle = -1, cores = 0;
};

int RunBatch(const RunArgs& a) {
  if (a.out.empty()) throw InputError("--out", "", "expected the dataset folder");
  if (a.engine != "local" && a.engine != "slurm")
    throw InputError("--engine", "", "expected local or slurm, got '" + a.engine + "'");
  std::vector<fs::path> inputs(a.inputs.begin(), a.inputs.end());
  CreateDirectories(a.out);
  const BatchLayout layout(fs::absolute(a.out).lexically_normal());
  BatchRun run;
  run.layout = layout;
  fs::path source;
  run.config = ChooseConfig(a.config, a.overrides, layout, &source);
  CheckStageOptions(run.config, source);
  run.stages = ParseStages(a.stages);
  run.retry_failed = a.retry_failed;
  run.program = ThisProgram();
  BatchLock lock(layout);
  if (SlurmBatchActive(layout))
    throw InputError(layout.SlurmJobs().string(), "",
                     "jobs of the last Slurm batch are still queued or running; wait for them "
                     "(scenelabel batch status) or scancel them");
  const std::vector<BatchScene> all = CollectBatchScenes(inputs, layout.dataset);
  WriteBatchScenes(layout, all);
  WriteFileAtomic(layout.Config(), run.config.text);
  CleanLeftovers(layout, all);
  run.scenes = OnlyScenes(all, a.scenes);
  for (const BatchScene& s : run.scenes) {
    for (size_t i = 0; i < all.size(); ++i)
      if (all[i].name == s.name) run.scene_indices.push_back(static_cast<int>(i));
  }
  if (a.dry_run && a.engine == "local") {
    const BatchStatus status = ComputeBatchStatus(layout, run.config, run.scenes, nullptr);
    std::fputs(FormatBatchStatus(status).c_str(), stdout);
    std::printf("batch: dry run: %zu scenes recorded in %s, nothing ran\n", all.size(),
                layout.Scenes().c_str());
    return 0;
  }
  if (a.engine == "slurm") return SubmitSlurmBatch(run, {a.wait, a.dry_run, a.throttle});
  LocalEngineOptions options;
  options.cores = a.cores;
  if (!a.memory.empty()) {
    const auto mb = ParseMemoryMb(a.memory);
    if (!mb) throw InputError("--memory", "", "expected e.g. 8G, got '" + a.memory + "'");
    options.memory_mb = *mb;
  }
  return RunLocalBatch(run, options);
}

// Sends this task's output to its log under .batch/tasks/ (Slurm's own output file keeps only
// what comes before).
void RedirectToLog(const fs::path& log) {
  CreateDirectories(log.parent_path());
  const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) return;
  std::fflush(stdout);
  std::fflush(stderr);
  ::dup2(fd, 1);
  ::dup2(fd, 2);
  ::close(fd);
}

int RunTask(const std::string& dataset, const std::string& stage_name, int index,
            const std::string& scene_name, bool retry_failed) {
  const BatchLayout layout(fs::absolute(dataset).lexically_normal());
  const BatchConfig config = RecordedConfig(layout);
  const auto stage = ParseStage(stage_name);
  if (!stage) throw InputError("--stage", "", "expected import, integrate, label or export");
  const std::vector<BatchScene> scenes = ReadBatchScenes(layout);
  if (scenes.empty())
    throw InputError(layout.Scenes().string(), "", "file not found: run batch first");
  const int cpus = config.Of(*stage).resources.cpus;
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, cpus);
  cv::setNumThreads(cpus);
  const bool slurm = !SlurmJobOfThisProcess().empty();
  if (*stage == Stage::kExport) {
    if (slurm) RedirectToLog(layout.TaskLog(BatchLayout::kDatasetTask, "export"));
    return RunExportTask(ExportTask(layout, config, scenes), RunCommandHere);
  }
  const BatchScene* scene = nullptr;
  for (size_t i = 0; i < scenes.size(); ++i)
    if (static_cast<int>(i) == index || scenes[i].name == scene_name) scene = &scenes[i];
  if (!scene)
    throw InputError("--index/--scene", "", "expected a scene of " + layout.Scenes().string());
  if (slurm) RedirectToLog(layout.TaskLog(scene->name, stage_name));
  return RunSceneTask(SceneTask(layout, config, *scene, *stage), RunCommandHere, retry_failed);
}

void AddStatus(CLI::App* batch) {
  struct Args {
    std::string dataset;
    bool json = false;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = batch->add_subcommand(
      "status",
      "Each scene's stages (done, stale, failed, running, queued, pending, awaiting "
      "annotation) and the counts");
  cmd->add_option("dataset", args->dataset, "The batch's dataset folder")->required();
  cmd->add_flag("--json", args->json, "Print it as JSON");
  cmd->callback([args]() {
    const BatchLayout layout(fs::absolute(args->dataset).lexically_normal());
    const std::vector<BatchScene> scenes = ReadBatchScenes(layout);
    if (scenes.empty())
      throw InputError(layout.Scenes().string(), "", "file not found: no batch ran here");
    const QueueStates queue = ReadSlurmQueue(layout, scenes);
    const BatchStatus status = ComputeBatchStatus(layout, RecordedConfig(layout), scenes, &queue);
    std::fputs((args->json ? BatchStatusJson(status) : FormatBatchStatus(status)).c_str(), stdout);
  });
}

void AddRunTask(CLI::App* batch) {
  struct Args {
    std::string dataset, stage, scene;
    int index = -1;
    bool retry_failed = false;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = batch->add_subcommand(
      "run-task", "Run one stage of one scene of a batch (what every engine runs)");
  cmd->add_option("dataset", args->dataset, "The batch's dataset folder")->required();
  cmd->add_option("--stage", args->stage, "import, integrate, label or export")->required();
  cmd->add_option("--index", args->index,
                  "The scene's position in .batch/scenes.json, from 0 (default: "
                  "$JOB_COMPLETION_INDEX of a Kubernetes Indexed Job, else $SLURM_ARRAY_TASK_ID)");
  cmd->add_option("--scene", args->scene, "... or its name");
  cmd->add_flag("--retry-failed", args->retry_failed,
                "Run it even when it failed before on the same inputs");
  cmd->callback([args]() {
    int index = args->index;
    for (const char* variable : {"JOB_COMPLETION_INDEX", "SLURM_ARRAY_TASK_ID"}) {
      const char* value = std::getenv(variable);
      if (index >= 0 || args->scene.size() || !value) continue;
      const auto parsed = ParseInt(value);
      if (!parsed || *parsed < 0) throw InputError(variable, "", "expected a task index");
      index = static_cast<int>(*parsed);
    }
    const int status = RunTask(args->dataset, args->stage, index, args->scene, args->retry_failed);
    if (status != 0) throw CLI::RuntimeError(status);
  });
}

}  // namespace

void AddBatchCommand(CLI::App& app) {
  auto args = std::make_shared<RunArgs>();
  CLI::App* cmd = app.add_subcommand(
      "batch",
      "Run import, integrate, label and export over many scenes, resumably, here or "
      "on a Slurm cluster");
  cmd->require_subcommand(0, 1);
  cmd->add_option("inputs", args->inputs, "Capture folders to import, or the dataset itself");
  cmd->add_option("--out,-o", args->out, "The dataset folder");
  cmd->add_option("--config", args->config,
                  "Stage options and resources (JSON; default <dataset>/batch.json)");
  cmd->add_option("--set", args->overrides,
                  "Override the config: integrate.cpus=4, label.options.every=2, "
                  "slurm.partition=debug (repeatable)")
      ->expected(1)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  cmd->add_option("--stages", args->stages, "Only these stages: import,integrate,label,export");
  cmd->add_option("--scenes", args->scenes, "Only these scenes, by name: a,b,...");
  cmd->add_option("--engine", args->engine, "local (default) or slurm")->capture_default_str();
  cmd->add_flag("--retry-failed", args->retry_failed, "Rerun only the tasks that failed");
  cmd->add_option("--cores", args->cores, "local: cores to use (default all)");
  cmd->add_option("--memory", args->memory, "local: memory to use, e.g. 8G (default available)");
  cmd->add_flag("--wait", args->wait, "slurm: wait until every job is done");
  cmd->add_flag("--dry-run", args->dry_run,
                "Record the scenes and config and show what would run (slurm: write the sbatch "
                "scripts), run and submit nothing");
  cmd->add_option("--throttle", args->throttle,
                  "slurm: at most this many tasks of a stage at once");
  AddStatus(cmd);
  AddRunTask(cmd);
  cmd->callback([args, cmd]() {
    if (!cmd->get_subcommands().empty()) return;
    const int status = RunBatch(*args);
    if (status != 0) throw CLI::RuntimeError(status);
  });
}

}  // namespace scenelabel::cli

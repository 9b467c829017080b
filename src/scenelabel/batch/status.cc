// `scenelabel batch status`: every task's state from the stamps, the task records and Slurm's
// queue, as a table or as JSON.
#include <cstdio>
#include <nlohmann/json.hpp>

#include "scenelabel/batch/engine.h"

namespace scenelabel {
namespace {

const std::vector<TaskState>& CountedStates() {
  static const std::vector<TaskState> states = {
      TaskState::kDone,   TaskState::kStale,   TaskState::kFailed,  TaskState::kRunning,
      TaskState::kQueued, TaskState::kPending, TaskState::kAwaiting};
  return states;
}

std::string Padded(const std::string& text, size_t width) {
  return text.size() >= width ? text + " " : text + std::string(width - text.size(), ' ');
}

nlohmann::json TaskJson(const TaskStatus& t) {
  nlohmann::json j = {{"state", TaskStateName(t.state)}, {"detail", t.detail}};
  if (t.stamp)
    j["stamp"] = {{"time", t.stamp->time},
                  {"host", t.stamp->host},
                  {"seconds", t.stamp->seconds},
                  {"version", t.stamp->version},
                  {"job", t.stamp->job}};
  return j;
}

}  // namespace

BatchStatus ComputeBatchStatus(const BatchLayout& layout, const BatchConfig& config,
                               const std::vector<BatchScene>& scenes, const QueueStates* queue) {
  BatchStatus status;
  for (const BatchScene& scene : scenes) {
    FileHashCache cache(layout.HashCache(scene.name));
    std::map<Stage, TaskStatus> tasks;
    for (Stage stage : SceneStages())
      tasks[stage] = SceneTask(layout, config, scene, stage).Status(&cache, queue);
    cache.Save();
    status.scenes.push_back(scene.name);
    status.tasks.push_back(std::move(tasks));
  }
  status.export_task = ExportTask(layout, config, scenes).Status(queue);
  return status;
}

bool AnyFailed(const BatchStatus& status) {
  for (const auto& tasks : status.tasks)
    for (const auto& [stage, t] : tasks)
      if (t.state == TaskState::kFailed) return true;
  return status.export_task.state == TaskState::kFailed;
}

std::string FormatBatchStatus(const BatchStatus& status) {
  size_t width = 8;
  for (const std::string& s : status.scenes) width = std::max(width, s.size() + 2);
  std::string out = Padded("scene", width);
  for (Stage stage : SceneStages()) out += Padded(StageName(stage), 21);
  out += "\n";
  std::string failures;
  for (size_t i = 0; i < status.scenes.size(); ++i) {
    out += Padded(status.scenes[i], width);
    for (Stage stage : SceneStages()) {
      const TaskStatus& t = status.tasks[i].at(stage);
      out += Padded(TaskStateName(t.state), 21);
      if (t.state == TaskState::kFailed)
        failures += "  " + status.scenes[i] + " " + StageName(stage) + ": " + t.detail + "\n";
    }
    out += "\n";
  }
  out += "export: " + std::string(TaskStateName(status.export_task.state));
  if (!status.export_task.detail.empty()) out += " (" + status.export_task.detail + ")";
  out += "\n\n" + Padded("", 11);
  for (TaskState s : CountedStates()) out += std::string(TaskStateName(s)) + "  ";
  out += "\n";
  for (Stage stage : SceneStages()) {
    out += Padded(StageName(stage), 11);
    for (TaskState s : CountedStates()) {
      int n = 0;
      for (const auto& tasks : status.tasks) n += tasks.at(stage).state == s;
      out += Padded(std::to_string(n), std::string(TaskStateName(s)).size() + 2);
    }
    out += "\n";
  }
  if (status.export_task.state == TaskState::kFailed)
    failures += "  export: " + status.export_task.detail + "\n";
  if (!failures.empty()) out += "\nfailed:\n" + failures;
  return out;
}

std::string BatchStatusJson(const BatchStatus& status) {
  nlohmann::json scenes = nlohmann::json::array();
  nlohmann::json counts = nlohmann::json::object();
  for (Stage stage : SceneStages())
    for (TaskState s : CountedStates()) counts[StageName(stage)][TaskStateName(s)] = 0;
  for (size_t i = 0; i < status.scenes.size(); ++i) {
    nlohmann::json stages = nlohmann::json::object();
    for (Stage stage : SceneStages()) {
      const TaskStatus& t = status.tasks[i].at(stage);
      stages[StageName(stage)] = TaskJson(t);
      if (t.state != TaskState::kNone)
        counts[StageName(stage)][TaskStateName(t.state)] =
            counts[StageName(stage)][TaskStateName(t.state)].get<int>() + 1;
    }
    scenes.push_back({{"name", status.scenes[i]}, {"stages", stages}});
  }
  return nlohmann::json{{"scenes", scenes},
                        {"export", TaskJson(status.export_task)},
                        {"counts", counts},
                        {"failed", AnyFailed(status)}}
             .dump(2) +
         "\n";
}

}  // namespace scenelabel

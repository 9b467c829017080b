#include "scenelabel/batch/batch.h"

#include <signal.h>

#include <algorithm>
#include <fstream>
#include <nlohmann/json.hpp>

#include "scenelabel/batch/fingerprint.h"
#include "scenelabel/importers/importer.h"
#include "scenelabel/io/annotations.h"
#include "scenelabel/util/error.h"
#include "scenelabel/util/fs.h"
#include "scenelabel/util/text.h"

namespace scenelabel {
namespace fs = std::filesystem;

namespace {

std::string Joined(const std::vector<std::string>& args) {
  std::string text;
  for (const std::string& a : args) text += a + "\x1f";
  return text;
}

// The frames and cameras `import` wrote: what integrate and label read of a scene.
void AddSceneFrames(const SceneLayout& s, Fingerprint* f, FileHashCache* cache) {
  f->AddFile("frames.csv", s.FramesCsv(), cache);
  f->AddFile("camera_intrinsics.json", s.Intrinsics(), cache);
  f->AddFile("capture.json", s.CaptureInfo(), cache);
  f->AddTree("depth", s.DepthDir(), cache);
  f->AddTree("color", s.ColorDir(), cache);
  f->AddTree("confidence", s.ConfidenceDir(), cache);
}

}  // namespace

std::vector<BatchScene> ReadBatchScenes(const BatchLayout& layout) {
  std::vector<BatchScene> scenes;
  if (!fs::exists(layout.Scenes())) return scenes;
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(ReadTextFile(layout.Scenes()));
    for (const auto& item : j.at("scenes"))
      scenes.push_back({item.at("name").get<std::string>(), item.value("capture", "")});
  } catch (const nlohmann::json::exception& e) {
    throw InputError(layout.Scenes().string(), "",
                     std::string("expected the batch's scene list: ") + e.what());
  }
  return scenes;
}

void WriteBatchScenes(const BatchLayout& layout, const std::vector<BatchScene>& scenes) {
  nlohmann::json list = nlohmann::json::array();
  for (const BatchScene& s : scenes)
    list.push_back({{"name", s.name}, {"capture", s.capture.string()}});
  CreateDirectories(layout.Root());
  WriteFileAtomic(layout.Scenes(), nlohmann::json{{"scenes", list}}.dump(2) + "\n");
}

std::vector<BatchScene> CollectBatchScenes(const std::vector<fs::path>& inputs,
                                           const fs::path& dataset) {
  const BatchLayout layout(dataset);
  std::vector<BatchScene> scenes = ReadBatchScenes(layout);
  auto add = [&](BatchScene scene, const fs::path& input) {
    for (BatchScene& s : scenes) {
      if (s.name != scene.name) continue;
      if (!scene.capture.empty() && !s.capture.empty() && s.capture != scene.capture)
        throw InputError(input.string(), "", "has the same scene name as " + s.capture.string());
      if (!scene.capture.empty()) s.capture = scene.capture;
      return;
    }
    scenes.push_back(std::move(scene));
  };
  const fs::path out = fs::weakly_canonical(dataset);
  for (const fs::path& input : inputs) {
    if (fs::exists(input) && fs::weakly_canonical(input) == out) {
      for (const fs::path& s : ScenesIn(dataset)) add({SceneLayout(s).Name(), {}}, input);
      continue;
    }
    DetectCaptureFormat(input);  // throws naming the folder when it is no capture
    const fs::path capture = fs::absolute(input).lexically_normal();
    std::string name = capture.filename().string();
    if (name.empty()) name = capture.parent_path().filename().string();
    add({name, capture}, input);
  }
  if (inputs.empty() && scenes.empty() && fs::is_directory(dataset)) {
    for (const fs::path& s : ScenesIn(dataset)) add({SceneLayout(s).Name(), {}}, dataset);
  }
  if (scenes.empty())
    throw InputError(dataset.string(), "", "expected captures to import or a dataset of scenes");
  return scenes;
}

const char* TaskStateName(TaskState state) {
  switch (state) {
    case TaskState::kDone:
      return "done";
    case TaskState::kStale:
      return "stale";
    case TaskState::kFailed:
      return "failed";
    case TaskState::kRunning:
      return "running";
    case TaskState::kQueued:
      return "queued";
    case TaskState::kPending:
      return "pending";
    case TaskState::kAwaiting:
      return "awaiting annotation";
    case TaskState::kNone:
      return "-";
  }
  return "?";
}

SceneTask::SceneTask(const BatchLayout& layout, const BatchConfig& config, const BatchScene& scene,
                     Stage stage)
    : layout_(layout), config_(config), scene_(scene), stage_(stage) {}

std::vector<std::string> SceneTask::CommandArgs() const {
  const std::string scene = scene_layout().root.string();
  std::vector<std::string> args;
  switch (stage_) {
    case Stage::kImport:
      args = {"import",  scene_.capture.string(), "--out", layout_.dataset.string(),
              "--force", "--keep-annotations"};
      break;
    case Stage::kIntegrate:
      args = {"integrate", scene};
      break;
    case Stage::kPropose:
      args = {"propose", scene};
      break;
    case Stage::kLabel:
      args = {"label", scene};
      break;
    case Stage::kExport:
      SL_CHECK(false);
  }
  const std::vector<std::string>& extra = config_.Of(stage_).args;
  args.insert(args.end(), extra.begin(), extra.end());
  return args;
}

std::optional<std::string> SceneTask::InputFingerprint(FileHashCache* cache) const {
  const SceneLayout s = scene_layout();
  Fingerprint f;
  f.AddText("stage", StageName(stage_));
  std::vector<std::string> options = config_.Of(stage_).args;
  f.AddText("options", Joined(options));
  switch (stage_) {
    case Stage::kImport:
      if (scene_.capture.empty() || !fs::is_directory(scene_.capture)) return std::nullopt;
      f.AddTree("capture", scene_.capture, cache);
      break;
    case Stage::kIntegrate:
      if (!fs::exists(s.FramesCsv())) return std::nullopt;
      AddSceneFrames(s, &f, cache);
      break;
    case Stage::kPropose:
      // What propose reads: the mesh, the first pose and gravity (for up), the classes; not
      // scene/up.json, which it writes, nor annotations.json, whose proposals it replaces.
      if (!fs::exists(s.IntegratedMesh())) return std::nullopt;
      f.AddFile("integrated.ply", s.IntegratedMesh(), cache);
      f.AddFile("trajectory.log", s.TrajectoryLog(), cache);
      f.AddFile("capture.json", s.CaptureInfo(), cache);
      f.AddFile("metadata.json", s.FindMetadata(), cache);
      break;
    case Stage::kLabel: {
      if (!fs::exists(s.IntegratedMesh())) return std::nullopt;
      AddSceneFrames(s, &f, cache);
      f.AddTree("scene", s.SceneDir(), cache);
      f.AddFile("metadata.json", s.FindMetadata(), cache);
      std::string annotations = "absent";
      if (fs::exists(s.Annotations())) {
        try {
          // What label reads: the boxes, keypoints and rectangles; not the top-level keys
          // beside them (proposals, the studio's own).
          Annotations a = ReadAnnotations(s.Annotations());
          a.extra = nlohmann::json::object();
          a.proposals.clear();
          annotations = AnnotationsToJson(a).dump();
        } catch (const InputError& e) {
          annotations = std::string("unreadable: ") + e.what();
        }
      }
      f.AddText("annotations", annotations);
      break;
    }
    case Stage::kExport:
      SL_CHECK(false);
  }
  return f.Hex();
}

bool SceneTask::AwaitingAnnotation() const {
  if (stage_ != Stage::kLabel) return false;
  const fs::path path = scene_layout().Annotations();
  if (!fs::exists(path)) return true;
  try {
    return ReadAnnotations(path).boxes.empty();
  } catch (const InputError&) {
    return false;  // label will fail with the file named
  }
}

namespace {

// Running, queued or interrupted, from the task's running record and Slurm's queue.
std::optional<TaskStatus> LiveStatus(const fs::path& running_path, const QueueStates* queue,
                                     const std::string& queue_key) {
  if (queue) {
    const auto q = queue->find(queue_key);
    if (q != queue->end()) {
      TaskStatus s;
      s.state = q->second == "RUNNING" || q->second == "COMPLETING" ? TaskState::kRunning
                                                                    : TaskState::kQueued;
      s.detail = "slurm job " + queue_key + " " + q->second;
      return s;
    }
  }
  const auto running = ReadTaskRunning(running_path);
  if (!running) return std::nullopt;
  TaskStatus s;
  const bool here = running->host == HostName();
  if ((here && ProcessAlive(running->pid)) || (!here && running->job.empty())) {
    s.state = TaskState::kRunning;
    s.detail =
        "pid " + std::to_string(running->pid) + " on " + running->host + " since " + running->time;
    return s;
  }
  s.state = TaskState::kFailed;
  s.interrupted = true;
  s.detail = "interrupted: the task ended without a result (killed or crashed); see its log";
  return s;
}

}  // namespace

TaskStatus SceneTask::Status(FileHashCache* cache, const QueueStates* queue) const {
  TaskStatus status;
  if (stage_ == Stage::kImport && scene_.capture.empty()) {
    status.state = TaskState::kNone;
    status.detail = "in the dataset already";
    return status;
  }
  const std::string stage = StageName(stage_);
  const std::optional<std::string> fingerprint = InputFingerprint(cache);
  status.fingerprint = fingerprint.value_or("");
  status.stamp = ReadStamp(scene_layout().Stamp(stage));
  if (stage_ == Stage::kImport && !fingerprint) {
    // The capture folder is gone (captures are often deleted once imported): the scene stays
    // as it was imported; without a scene there is nothing to go on.
    status.state = status.stamp ? TaskState::kDone : TaskState::kFailed;
    status.detail = scene_.capture.string() + ": capture folder not found" +
                    (status.stamp ? "; the scene stays as imported" : "");
    return status;
  }
  if (auto live =
          LiveStatus(layout_.TaskRunning(scene_.name, stage), queue, stage + ":" + scene_.name)) {
    live->fingerprint = status.fingerprint;
    live->stamp = status.stamp;
    return *live;
  }
  if (status.stamp && fingerprint && status.stamp->fingerprint == *fingerprint) {
    status.state = TaskState::kDone;
    status.detail = status.stamp->time;
    return status;
  }
  const auto failure = ReadTaskFailure(layout_.TaskFailed(scene_.name, stage));
  if (failure && fingerprint && failure->fingerprint == *fingerprint) {
    status.state = TaskState::kFailed;
    status.detail = failure->error;
    return status;
  }
  if (AwaitingAnnotation() && fingerprint) {
    status.state = TaskState::kAwaiting;
    return status;
  }
  status.state = status.stamp ? TaskState::kStale : TaskState::kPending;
  if (status.stamp) status.detail = fingerprint ? "inputs changed" : "inputs missing";
  return status;
}

ExportTask::ExportTask(const BatchLayout& layout, const BatchConfig& config,
                       const std::vector<BatchScene>& scenes)
    : layout_(layout), config_(config), scenes_(scenes) {}

std::vector<std::string> ExportTask::LabelledScenes() const {
  std::vector<std::string> labelled;
  for (const BatchScene& scene : scenes_) {
    FileHashCache cache(layout_.HashCache(scene.name));
    const SceneTask label(layout_, config_, scene, Stage::kLabel);
    if (label.Status(&cache, nullptr).state == TaskState::kDone) labelled.push_back(scene.name);
    cache.Save();
  }
  std::sort(labelled.begin(), labelled.end());
  return labelled;
}

fs::path ExportTask::Out() const {
  const std::vector<std::string>& args = config_.Of(Stage::kExport).args;
  for (size_t i = 0; i + 1 < args.size(); ++i)
    if (args[i] == "--out") return args[i + 1];
  return layout_.DefaultExportOut();
}

std::vector<std::string> ExportTask::CommandArgs(const std::vector<std::string>& labelled) const {
  std::string scenes;
  for (const std::string& s : labelled) scenes += (scenes.empty() ? "" : ",") + s;
  std::vector<std::string> args = {"export", layout_.dataset.string(), "--overwrite", "--scenes",
                                   scenes};
  const std::vector<std::string>& extra = config_.Of(Stage::kExport).args;
  if (std::find(extra.begin(), extra.end(), "--out") == extra.end()) {
    args.push_back("--out");
    args.push_back(layout_.DefaultExportOut().string());
  }
  if (std::find(extra.begin(), extra.end(), "--format") == extra.end()) {
    args.push_back("--format");
    args.push_back("coco");
  }
  args.insert(args.end(), extra.begin(), extra.end());
  return args;
}

std::string ExportTask::InputFingerprint(const std::vector<std::string>& labelled) const {
  Fingerprint f;
  f.AddText("stage", "export");
  f.AddText("options", Joined(config_.Of(Stage::kExport).args));  // not the dataset's path
  for (const std::string& name : labelled) {
    const auto stamp = ReadStamp(SceneLayout(layout_.dataset / name).Stamp("label"));
    f.AddText("label/" + name, stamp ? stamp->fingerprint : "absent");
  }
  return f.Hex();
}

TaskStatus ExportTask::Status(const QueueStates* queue) const {
  TaskStatus status;
  const std::vector<std::string> labelled = LabelledScenes();
  status.fingerprint = InputFingerprint(labelled);
  status.stamp = ReadStamp(layout_.ExportStamp());
  if (auto live =
          LiveStatus(layout_.TaskRunning(BatchLayout::kDatasetTask, "export"), queue, "export")) {
    live->fingerprint = status.fingerprint;
    return *live;
  }
  if (labelled.empty()) {
    status.state = TaskState::kNone;
    status.detail = "no labelled scene yet";
    return status;
  }
  if (status.stamp && status.stamp->fingerprint == status.fingerprint) {
    status.state = TaskState::kDone;
    status.detail = std::to_string(labelled.size()) + " scenes, " + status.stamp->time;
    return status;
  }
  const auto failure = ReadTaskFailure(layout_.TaskFailed(BatchLayout::kDatasetTask, "export"));
  if (failure && failure->fingerprint == status.fingerprint) {
    status.state = TaskState::kFailed;
    status.detail = failure->error;
    return status;
  }
  status.state = status.stamp ? TaskState::kStale : TaskState::kPending;
  return status;
}

}  // namespace scenelabel

// The batch's pieces without running a stage: the config file, fingerprints and their cache,
// stamps, the task records, each task's state and the status table.
#include "scenelabel/batch/batch.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <fstream>
#include <nlohmann/json.hpp>

#include "scenelabel/batch/engine.h"
#include "scenelabel/batch/fingerprint.h"
#include "scenelabel/util/error.h"
#include "scenelabel/util/text.h"
#include "testing/testing.h"

namespace scenelabel {
namespace {
namespace fs = std::filesystem;
using testing::TempDir;

void Write(const fs::path& path, const std::string& text) { testing::WriteText(path, text); }

TEST(BatchConfig, StageOptionsBecomeTheCommandsOwnFlags) {
  const BatchConfig c = ParseBatchConfig(R"({
    "integrate": {"options": {"voxel-size": 0.005, "no-cloud": true, "geometric": false},
                  "cpus": 1, "memory": "2G", "time": "1:30:00"},
    "label": {"options": {"every": 2, "frames": [0, 5, 9]}},
    "slurm": {"partition": "gpu", "throttle": 4, "sbatch_args": ["--qos=low"]}
  })",
                                         "batch.json");
  EXPECT_EQ(c.Of(Stage::kIntegrate).args,
            (std::vector<std::string>{"--no-cloud", "--voxel-size", "0.005"}));
  EXPECT_EQ(c.Of(Stage::kLabel).args,
            (std::vector<std::string>{"--every", "2", "--frames", "0,5,9"}));
  EXPECT_TRUE(c.Of(Stage::kImport).args.empty());
  EXPECT_EQ(c.Of(Stage::kIntegrate).resources.cpus, 1);
  EXPECT_EQ(c.Of(Stage::kIntegrate).resources.memory_mb, 2048);
  EXPECT_EQ(c.Of(Stage::kIntegrate).resources.time_minutes, 90);
  EXPECT_EQ(c.Of(Stage::kLabel).resources.partition, "gpu");
  EXPECT_EQ(c.Of(Stage::kLabel).resources.sbatch_args, std::vector<std::string>{"--qos=low"});
  EXPECT_EQ(c.throttle, 4);
}

TEST(BatchConfig, MistakesNameTheFileAndTheEntry) {
  auto error = [](const std::string& text) {
    try {
      ParseBatchConfig(text, "batch.json");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(error("[1]").find("batch.json"), std::string::npos);
  EXPECT_NE(error(R"({"integrat": {}})").find("integrat"), std::string::npos);
  EXPECT_NE(error(R"({"label": {"cpu": 2}})").find("label.cpu"), std::string::npos);
  EXPECT_NE(error(R"({"label": {"cpus": 0}})").find("label.cpus"), std::string::npos);
  EXPECT_NE(error(R"({"import": {"options": {"out": "x"}}})").find("set by batch"),
            std::string::npos);
  EXPECT_NE(error(R"({"label": {"options": {"every": {"a": 1}}}})").find("label.options.every"),
            std::string::npos);
  EXPECT_NE(error(R"({"integrate": {"memory": "lots"}})").find("integrate.memory"),
            std::string::npos);
  EXPECT_NE(error("{not json").find("expected JSON"), std::string::npos);
}

TEST(BatchConfig, CommandLineOverridesWinOverTheFile) {
  const std::string text = ApplyConfigOverrides(
      R"({"integrate": {"cpus": 2, "options": {"voxel-size": 0.01}}})",
      {"integrate.cpus=1", "integrate.options.voxel-size=0.005", "label.options.no-refine=true",
       "slurm.partition=debug", "export.options.format=yolo"},
      "--set");
  const BatchConfig c = ParseBatchConfig(text, "--set");
  EXPECT_EQ(c.Of(Stage::kIntegrate).resources.cpus, 1);
  EXPECT_EQ(c.Of(Stage::kIntegrate).args, (std::vector<std::string>{"--voxel-size", "0.005"}));
  EXPECT_EQ(c.Of(Stage::kLabel).args, std::vector<std::string>{"--no-refine"});
  EXPECT_EQ(c.Of(Stage::kExport).args, (std::vector<std::string>{"--format", "yolo"}));
  EXPECT_EQ(c.Of(Stage::kLabel).resources.partition, "debug");
  EXPECT_THROW(ApplyConfigOverrides("{}", {"cpus=2"}, "--set"), InputError);
  EXPECT_THROW(ApplyConfigOverrides("{}", {"integrate.cpus"}, "--set"), InputError);
}

TEST(BatchConfig, MemoryAndTimeInSlurmsNotation) {
  EXPECT_EQ(ParseMemoryMb("4G"), 4096);
  EXPECT_EQ(ParseMemoryMb("512M"), 512);
  EXPECT_EQ(ParseMemoryMb("300"), 300);
  EXPECT_FALSE(ParseMemoryMb("4X").has_value());
  EXPECT_FALSE(ParseMemoryMb("-1G").has_value());
  EXPECT_EQ(ParseTimeMinutes("90"), 90);
  EXPECT_EQ(ParseTimeMinutes("1:30:00"), 90);
  EXPECT_EQ(ParseTimeMinutes("10:30"), 11);  // minutes:seconds, rounded up
  EXPECT_EQ(ParseTimeMinutes("2-00:00:00"), 2880);
  EXPECT_EQ(ParseTimeMinutes("1-2:30"), 1440 + 150);
  EXPECT_FALSE(ParseTimeMinutes("soon").has_value());
}

TEST(Fingerprint, HashesContentNotTimesAndACopyMatches) {
  TempDir dir;
  Write(dir / "a/x.txt", "one");
  Write(dir / "a/sub/y.txt", "two");
  Write(dir / "a/.hidden", "ignored");
  FileHashCache cache(dir / "cache.json");
  auto tree = [&](const fs::path& root) {
    Fingerprint f;
    f.AddTree("t", root, &cache);
    f.AddText("options", "--every 2");
    return f.Hex();
  };
  const std::string before = tree(dir / "a");
  EXPECT_EQ(before.size(), 64u);
  testing::CopyTree(dir / "a", dir / "b");  // new mtimes and inodes, same content
  EXPECT_EQ(tree(dir / "b"), before);
  Write(dir / "a/.hidden", "changed");
  EXPECT_EQ(tree(dir / "a"), before);
  Write(dir / "a/sub/y.txt", "tw0");
  EXPECT_NE(tree(dir / "a"), before);
  fs::rename(dir / "a/sub/y.txt", dir / "a/sub/z.txt");
  EXPECT_NE(tree(dir / "a"), tree(dir / "b"));
  EXPECT_EQ(Sha256Hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
}

TEST(Fingerprint, CacheIsReusedAndADamagedCacheOnlyCostsARead) {
  TempDir dir;
  Write(dir / "f.bin", std::string(100000, 'x'));
  {
    FileHashCache cache(dir / "cache.json");
    EXPECT_EQ(cache.Hash(dir / "f.bin"), Sha256Hex(std::string(100000, 'x')));
    cache.Save();
  }
  EXPECT_TRUE(fs::exists(dir / "cache.json"));
  Write(dir / "cache.json", "{ torn");
  FileHashCache damaged(dir / "cache.json");
  EXPECT_EQ(damaged.Hash(dir / "f.bin"), Sha256Hex(std::string(100000, 'x')));
  EXPECT_THROW(damaged.Hash(dir / "missing.bin"), InputError);
}

TEST(Stamp, RoundTripsAndATornStampIsNoStamp) {
  TempDir dir;
  Stamp s;
  s.stage = "label";
  s.fingerprint = "abc";
  s.version = VersionText();
  s.time = UtcNow();
  s.host = HostName();
  s.seconds = 1.5;
  WriteStamp(dir / "stamps/label.json", s);
  const auto back = ReadStamp(dir / "stamps/label.json");
  ASSERT_TRUE(back);
  EXPECT_EQ(back->fingerprint, "abc");
  EXPECT_EQ(back->seconds, 1.5);
  EXPECT_EQ(back->time.size(), 20u);
  Write(dir / "stamps/label.json", R"({"stage": "lab)");
  EXPECT_FALSE(ReadStamp(dir / "stamps/label.json"));
  EXPECT_FALSE(ReadStamp(dir / "none.json"));
  EXPECT_TRUE(ProcessAlive(::getpid()));
  EXPECT_FALSE(ProcessAlive(0));
}

// A dataset with one scene per state, made by hand: the files each state is decided on.
class BatchStates : public ::testing::Test {
 protected:
  void SetUp() override {
    config_ = DefaultBatchConfig();
    for (const char* name :
         {"done", "stale", "failed", "running", "queued", "pending", "awaiting", "interrupted"}) {
      const fs::path capture = dir_ / "captures" / name;
      Write(capture / "frames.csv", "timestamp,frame\n");
      scenes_.push_back({name, capture});
    }
  }
  SceneTask Import(const std::string& name) const {
    for (const BatchScene& s : scenes_)
      if (s.name == name) return SceneTask(layout_, config_, s, Stage::kImport);
    throw std::logic_error(name);
  }
  void Stamped(const std::string& name, const std::string& fingerprint) {
    Stamp s;
    s.stage = "import";
    s.fingerprint = fingerprint;
    s.time = UtcNow();
    WriteStamp(SceneLayout(layout_.dataset / name).Stamp("import"), s);
  }
  std::string Fingerprint(const std::string& name) {
    FileHashCache cache;
    return *Import(name).InputFingerprint(&cache);
  }

  TempDir dir_;
  BatchLayout layout_{dir_ / "ds"};
  BatchConfig config_;
  std::vector<BatchScene> scenes_;
};

TEST_F(BatchStates, EachStateFromItsRecords) {
  Stamped("done", Fingerprint("done"));
  Stamped("stale", "an older fingerprint");
  WriteTaskFailure(
      layout_.TaskFailed("failed", "import"),
      {"x.csv: line 3: expected 9 fields", Fingerprint("failed"), 2, UtcNow(), HostName(), ""});
  WriteTaskRunning(layout_.TaskRunning("running", "import"),
                   {static_cast<long long>(::getpid()), HostName(), "", UtcNow()});
  WriteTaskRunning(layout_.TaskRunning("interrupted", "import"),
                   {999999999, HostName(), "", UtcNow()});
  const QueueStates queue = {{"import:queued", "PENDING"}};
  FileHashCache cache;
  auto state = [&](const std::string& name) { return Import(name).Status(&cache, &queue); };
  EXPECT_EQ(state("done").state, TaskState::kDone);
  EXPECT_EQ(state("stale").state, TaskState::kStale);
  EXPECT_EQ(state("failed").state, TaskState::kFailed);
  EXPECT_EQ(state("failed").detail, "x.csv: line 3: expected 9 fields");
  EXPECT_EQ(state("running").state, TaskState::kRunning);
  EXPECT_EQ(state("queued").state, TaskState::kQueued);
  EXPECT_EQ(state("pending").state, TaskState::kPending);
  EXPECT_EQ(state("interrupted").state, TaskState::kFailed);
  EXPECT_TRUE(state("interrupted").interrupted);
  // Inputs that changed after a failure make it pending again.
  Write(dir_ / "captures/failed/frames.csv", "timestamp,frame\n0,0\n");
  EXPECT_EQ(state("failed").state, TaskState::kPending);

  // Label waits for boxes: no annotations.json, or one without boxes.
  const SceneLayout awaiting(layout_.dataset / "awaiting");
  Write(awaiting.FramesCsv(), "");
  Write(awaiting.IntegratedMesh(), "ply");
  const SceneTask label(layout_, config_, scenes_[6], Stage::kLabel);
  EXPECT_EQ(label.Status(&cache, nullptr).state, TaskState::kAwaiting);
  Write(awaiting.Annotations(), R"({"bounding_boxes": []})");
  EXPECT_EQ(label.Status(&cache, nullptr).state, TaskState::kAwaiting);
  // A scene that is not imported yet has no label inputs: pending, not awaiting.
  const SceneTask unimported(layout_, config_, scenes_[5], Stage::kLabel);
  EXPECT_EQ(unimported.Status(&cache, nullptr).state, TaskState::kPending);
  EXPECT_TRUE(unimported.Status(&cache, nullptr).fingerprint.empty());
}

TEST_F(BatchStates, StatusTableAndJsonCountEveryState) {
  Stamped("done", Fingerprint("done"));
  WriteTaskFailure(layout_.TaskFailed("failed", "import"),
                   {"bad input", Fingerprint("failed"), 2, UtcNow(), HostName(), ""});
  const QueueStates queue = {{"import:queued", "RUNNING"}};
  const BatchStatus status = ComputeBatchStatus(layout_, config_, scenes_, &queue);
  const std::string table = FormatBatchStatus(status);
  EXPECT_NE(table.find("failed:\n  failed import: bad input"), std::string::npos) << table;
  EXPECT_TRUE(AnyFailed(status));
  const nlohmann::json j = nlohmann::json::parse(BatchStatusJson(status));
  EXPECT_EQ(j["scenes"].size(), scenes_.size());
  EXPECT_EQ(j["counts"]["import"]["done"], 1);
  EXPECT_EQ(j["counts"]["import"]["failed"], 1);
  EXPECT_EQ(j["counts"]["import"]["running"], 1);
  EXPECT_EQ(j["counts"]["import"]["pending"], 5);
  EXPECT_EQ(j["scenes"][0]["stages"]["import"]["state"], "done");
  EXPECT_EQ(j["export"]["state"], "-");
  EXPECT_TRUE(j["failed"].get<bool>());
}

TEST(BatchScenes, CapturesAndTheDatasetItself) {
  TempDir dir;
  Write(dir / "cap/odometry.csv", "");
  Write(dir / "cap/camera_matrix.csv", "");
  fs::create_directories(dir / "cap/depth");
  Write(dir / "ds/old/frames.csv", "");
  const std::vector<BatchScene> scenes = CollectBatchScenes({dir / "cap", dir / "ds"}, dir / "ds");
  ASSERT_EQ(scenes.size(), 2u);
  EXPECT_EQ(scenes[0].name, "cap");
  EXPECT_EQ(scenes[0].capture, fs::absolute(dir / "cap"));
  EXPECT_EQ(scenes[1].name, "old");
  EXPECT_TRUE(scenes[1].capture.empty());
  WriteBatchScenes(BatchLayout(dir / "ds"), scenes);
  EXPECT_EQ(ReadBatchScenes(BatchLayout(dir / "ds")).size(), 2u);
  EXPECT_EQ(CollectBatchScenes({}, dir / "ds").size(), 2u);  // the recorded list
  EXPECT_THROW(CollectBatchScenes({dir / "nothing"}, dir / "ds"), InputError);
}

TEST(BatchLock, OneBatchAtATimeWithTheHolderNamed) {
  TempDir dir;
  const BatchLayout layout(dir / "ds");
  std::optional<BatchLock> first(std::in_place, layout);
  // flock locks belong to the open file: a second open in this process conflicts too.
  try {
    BatchLock second(layout);
    ADD_FAILURE() << "a second lock was granted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("another batch is running"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("pid " + std::to_string(::getpid())), std::string::npos);
  }
  first.reset();
  EXPECT_NO_THROW(BatchLock again(layout));
}

TEST(BatchLeftovers, StagingFoldersOfKilledRunsAreRemoved) {
  TempDir dir;
  const BatchLayout layout(dir / "ds");
  fs::create_directories(dir / "ds/.s1.partial-abc123/depth");
  fs::create_directories(dir / "ds/s1/.scene.partial-x9");
  fs::create_directories(dir / "ds/s1/.labels.old-y8");
  fs::create_directories(dir / "ds/s1/scene");
  WriteTaskRunning(layout.TaskRunning("s1", "integrate"), {999999999, HostName(), "", UtcNow()});
  CleanLeftovers(layout, {{"s1", {}}});
  EXPECT_FALSE(fs::exists(dir / "ds/.s1.partial-abc123"));
  EXPECT_FALSE(fs::exists(dir / "ds/s1/.scene.partial-x9"));
  EXPECT_FALSE(fs::exists(dir / "ds/s1/.labels.old-y8"));
  EXPECT_TRUE(fs::exists(dir / "ds/s1/scene"));
  EXPECT_FALSE(fs::exists(layout.TaskRunning("s1", "integrate")));
}

TEST(KubernetesManifest, IsAnIndexedJobRunningOneStagesTasks) {
  const fs::path path =
      testing::SourceDir() / "deploy" / "kubernetes" / "scenelabel-stage-job.json";
  const nlohmann::json job = nlohmann::json::parse(ReadTextFile(path));
  EXPECT_EQ(job["apiVersion"], "batch/v1");
  EXPECT_EQ(job["kind"], "Job");
  const nlohmann::json& spec = job["spec"];
  EXPECT_EQ(spec["completionMode"], "Indexed");
  EXPECT_GE(spec["completions"].get<int>(), 1);
  const nlohmann::json& pod = spec["template"]["spec"];
  EXPECT_EQ(pod["restartPolicy"], "Never");
  ASSERT_EQ(pod["containers"].size(), 1u);
  const nlohmann::json& c = pod["containers"][0];
  const std::vector<std::string> command = c["command"];
  ASSERT_GE(command.size(), 6u);
  EXPECT_EQ(std::vector<std::string>(command.begin(), command.begin() + 3),
            (std::vector<std::string>{"scenelabel", "batch", "run-task"}));
  // No --index: run-task reads JOB_COMPLETION_INDEX, which Kubernetes sets for Indexed Jobs.
  EXPECT_EQ(std::find(command.begin(), command.end(), "--index"), command.end());
  const auto stage = std::find(command.begin(), command.end(), "--stage");
  ASSERT_NE(stage, command.end());
  EXPECT_TRUE(ParseStage(*(stage + 1)).has_value());
  // The dataset is on the shared volume the pod mounts.
  const std::string mount = c["volumeMounts"][0]["mountPath"];
  EXPECT_EQ(command[3].rfind(mount + "/", 0), 0u) << command[3];
  EXPECT_EQ(pod["volumes"][0]["name"], c["volumeMounts"][0]["name"]);
  EXPECT_TRUE(pod["volumes"][0].contains("persistentVolumeClaim"));
  EXPECT_TRUE(c["resources"]["requests"].contains("cpu"));
}

}  // namespace
}  // namespace scenelabel

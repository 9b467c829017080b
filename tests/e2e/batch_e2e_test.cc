// `scenelabel batch` with the local engine, end to end on small synth captures: every stage
// runs, a rerun runs nothing, an edited annotations.json redoes that scene's label and the
// export only, a killed runner leaves no child and no half-written folder and the rerun finishes
// the rest, bad captures fail alone with their one-line errors (exit 3), one batch at a time;
// and `batch status` on twelve scenes in every state.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <nlohmann/json.hpp>
#include <thread>

#include "scenelabel/batch/batch.h"
#include "scenelabel/batch/config.h"
#include "scenelabel/batch/fingerprint.h"
#include "scenelabel/batch/stamp.h"
#include "scenelabel/io/scene_layout.h"
#include "scenelabel/util/text.h"
#include "testing/testing.h"

namespace scenelabel {
namespace {
namespace fs = std::filesystem;
using testing::CliResult;
using testing::RunCli;
using testing::TempDir;

nlohmann::json ReadJson(const fs::path& path) { return nlohmann::json::parse(ReadTextFile(path)); }

// Every stamp of the dataset: <scene>/<stage> -> the file's text.
std::map<std::string, std::string> Stamps(const fs::path& ds) {
  std::map<std::string, std::string> stamps;
  for (const auto& scene : fs::directory_iterator(ds)) {
    const fs::path dir = SceneLayout(scene.path()).StampsDir();
    if (!fs::is_directory(dir)) continue;
    for (const auto& s : fs::directory_iterator(dir))
      stamps[scene.path().filename().string() + "/" + s.path().stem().string()] =
          ReadTextFile(s.path());
  }
  if (fs::exists(BatchLayout(ds).ExportStamp()))
    stamps["export"] = ReadTextFile(BatchLayout(ds).ExportStamp());
  return stamps;
}

// What changed between two stamp sets.
std::set<std::string> Changed(const std::map<std::string, std::string>& before,
                              const std::map<std::string, std::string>& after) {
  std::set<std::string> changed;
  for (const auto& [key, text] : after)
    if (!before.count(key) || before.at(key) != text) changed.insert(key);
  return changed;
}

// Hidden staging folders anywhere below `dir`.
std::vector<fs::path> Leftovers(const fs::path& dir) {
  std::vector<fs::path> found;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    if (name.find(".partial-") != std::string::npos || name.find(".old-") != std::string::npos)
      found.push_back(e.path());
  }
  return found;
}

// Processes whose command line mentions `text`.
int ProcessesWith(const std::string& text) {
  int n = 0;
  for (const auto& e : fs::directory_iterator("/proc")) {
    const std::string pid = e.path().filename().string();
    if (pid.find_first_not_of("0123456789") != std::string::npos) continue;
    std::ifstream in(e.path() / "cmdline");
    std::string cmd((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (cmd.find(text) != std::string::npos && std::to_string(::getpid()) != pid) ++n;
  }
  return n;
}

class BatchE2E : public ::testing::Test {
 protected:
  // Four small captures, and two broken copies: a truncated video, a NaN in the odometry.
  static fs::path Captures() {
    static std::string error;
    static bool done = false;
    if (!done) {
      done = true;
      static TempDir dir;
      std::vector<std::vector<std::string>> runs;
      for (int seed : {1, 2, 3, 4}) {
        runs.push_back({"synth", "@DIR@/caps/c" + std::to_string(seed), "--seed",
                        std::to_string(seed), "--frames", "20", "--width", "160", "--height", "120",
                        "--depth-width", "128", "--depth-height", "96", "-q"});
      }
      error = testing::RunCliCached(dir.path(), runs);
      captures_ = dir.path() / "caps";
      if (error.empty()) {
        testing::CopyTree(captures_ / "c1", captures_ / "bad_video");
        fs::resize_file(captures_ / "bad_video" / "rgb.mp4", 3000);
        testing::CopyTree(captures_ / "c2", captures_ / "bad_pose");
        testing::ReplaceCsvField(captures_ / "bad_pose/odometry.csv", 5, 3, " nan");
      }
    }
    EXPECT_TRUE(error.empty()) << error;
    return captures_;
  }
  std::vector<std::string> BatchArgs(const std::vector<std::string>& names) {
    std::vector<std::string> args = {"batch"};
    for (const std::string& n : names) args.push_back((Captures() / n).string());
    args.insert(args.end(), {"--out", Dataset().string()});
    return args;
  }
  fs::path Dataset() const { return work_.path() / "ds"; }
  nlohmann::json Status() {
    const CliResult r = RunCli({"batch", "status", Dataset().string(), "--json"});
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return nlohmann::json::parse(r.out);
  }

  static fs::path captures_;
  TempDir work_;
};
fs::path BatchE2E::captures_;

TEST_F(BatchE2E, RunsEveryStageThenOnlyWhatChangedAndBadScenesFailAlone) {
  CliResult r = RunCli(BatchArgs({"c1", "c2", "c3", "bad_video", "bad_pose"}));
  EXPECT_EQ(r.exit_code, 3) << r.err;
  nlohmann::json s = Status();
  EXPECT_EQ(s["counts"]["import"]["done"], 3);
  EXPECT_EQ(s["counts"]["import"]["failed"], 2);
  EXPECT_EQ(s["counts"]["integrate"]["done"], 3);
  EXPECT_EQ(s["counts"]["label"]["done"], 3);
  EXPECT_EQ(s["export"]["state"], "done");
  for (const auto& scene : s["scenes"]) {
    const std::string name = scene["name"];
    const std::string detail = scene["stages"]["import"]["detail"];
    if (name == "bad_video") EXPECT_NE(detail.find("rgb.mp4"), std::string::npos) << detail;
    if (name == "bad_pose")
      EXPECT_NE(detail.find("odometry.csv: line 6"), std::string::npos) << detail;
  }
  const CliResult table = RunCli({"batch", "status", Dataset().string()});
  EXPECT_NE(table.out.find("bad_pose import: "), std::string::npos) << table.out;
  EXPECT_TRUE(fs::exists(BatchLayout(Dataset()).TaskLog("c1", "integrate")));
  const fs::path coco = Dataset() / "export" / "annotations";
  EXPECT_TRUE(fs::is_directory(coco)) << "the export went elsewhere";

  // A rerun runs nothing: every stamp stays as it was.
  const auto before = Stamps(Dataset());
  EXPECT_EQ(before.size(), 13u);  // 3 scenes x 4 stages + export
  r = RunCli({"batch", "--out", Dataset().string()});
  EXPECT_EQ(r.exit_code, 3) << r.err;
  EXPECT_TRUE(Changed(before, Stamps(Dataset())).empty());

  // The propose stage left proposals beside the boxes; other proposals change nothing that
  // propose or label reads.
  const fs::path annotations = Dataset() / "c2" / "annotations.json";
  nlohmann::json a = ReadJson(annotations);
  EXPECT_TRUE(a.contains("proposals")) << a.dump();
  a["proposals"] = nlohmann::json::array({{{"class_id", 0},
                                           {"position", {0, 0, 0}},
                                           {"dimensions", {0.1, 0.1, 0.1}},
                                           {"score", 0.5}}});
  testing::WriteText(annotations, a.dump());
  r = RunCli({"batch", "--out", Dataset().string()});
  EXPECT_TRUE(Changed(before, Stamps(Dataset())).empty());
  // A moved box redoes c2's label and the export, nothing else.
  a["bounding_boxes"][0]["dimensions"][0] =
      a["bounding_boxes"][0]["dimensions"][0].get<double>() * 1.2;
  testing::WriteText(annotations, a.dump());
  r = RunCli({"batch", "--out", Dataset().string()});
  EXPECT_EQ(r.exit_code, 3) << r.err;
  EXPECT_EQ(Changed(before, Stamps(Dataset())), (std::set<std::string>{"c2/label", "export"}));

  // --retry-failed reruns the failures only (they fail again: their inputs are still bad).
  const auto after_edit = Stamps(Dataset());
  r = RunCli({"batch", "--out", Dataset().string(), "--retry-failed"});
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_NE(r.err.find("import    bad_video FAILED"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("c1 done"), std::string::npos) << r.err;
  EXPECT_TRUE(Changed(after_edit, Stamps(Dataset())).empty());
  // A task alone does the same: a failure on the same inputs is not run again without the flag.
  const CliResult task =
      RunCli({"batch", "run-task", Dataset().string(), "--stage", "import", "--scene", "bad_pose"});
  EXPECT_EQ(task.exit_code, 2);
  EXPECT_NE(task.err.find("failed before on the same inputs"), std::string::npos) << task.err;
}

TEST_F(BatchE2E, AKilledRunnerLeavesNoChildAndTheRerunFinishes) {
  std::vector<std::string> args = BatchArgs({"c1", "c2", "c3", "c4"});
  args.insert(args.begin(), testing::CliBinary());
  const pid_t runner = ::fork();
  if (runner == 0) {
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    const int null = ::open("/dev/null", O_WRONLY);
    ::dup2(null, 1);
    ::dup2(null, 2);
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  // Kill it once an integrate runs.
  const BatchLayout layout(Dataset());
  bool integrating = false;
  for (int i = 0; i < 2400 && !integrating; ++i) {  // up to 2 min: a loaded machine imports slowly
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    for (const char* scene : {"c1", "c2", "c3", "c4"})
      integrating = integrating || fs::exists(layout.TaskRunning(scene, "integrate"));
  }
  ASSERT_TRUE(integrating) << "no integrate started";
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  ::kill(runner, SIGKILL);
  int status = 0;
  ::waitpid(runner, &status, 0);
  int alive = 1;
  for (int i = 0; i < 100 && alive > 0; ++i) {
    alive = ProcessesWith(Dataset().string());
    if (alive > 0) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  EXPECT_EQ(alive, 0) << "a task outlived its runner";
  const auto before = Stamps(Dataset());
  EXPECT_EQ(before.count("c1/import") + before.count("c2/import"), 2u);

  const CliResult r = RunCli({"batch", "--out", Dataset().string()});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  const auto after = Stamps(Dataset());
  EXPECT_EQ(after.size(), 17u);  // 4 scenes x 4 stages + export
  for (const auto& [key, text] : before) EXPECT_EQ(after.at(key), text) << key << " was redone";
  EXPECT_TRUE(Leftovers(Dataset()).empty()) << Leftovers(Dataset()).front();
  EXPECT_EQ(Status()["counts"]["label"]["done"], 4);
}

TEST_F(BatchE2E, OneBatchAtATimeAndABadConfigNamesItsEntry) {
  fs::create_directories(Dataset());
  {
    const BatchLock held{BatchLayout(Dataset())};
    const CliResult r = RunCli(BatchArgs({"c1"}));
    testing::ExpectInputError(r, (Dataset() / ".batch" / "lock").string(),
                              "another batch is running");
  }
  const fs::path config = work_.path() / "batch.json";
  testing::WriteText(config, R"({"integrate": {"options": {"voxel-sise": 0.01}}})");
  std::vector<std::string> args = BatchArgs({"c1"});
  args.insert(args.end(), {"--config", config.string()});
  testing::ExpectInputError(RunCli(args), config.string(), "voxel-sise");
  testing::WriteText(
      config,
      R"({"integrate": {"options": {"voxel-size": 0.02}}, "label": {"options": {"no-refine": true}}})");
  const CliResult r = RunCli(args);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json report = ReadJson(SceneLayout(Dataset() / "c1").IntegrateReport());
  EXPECT_NE(report.dump().find("\"voxel_size_m\":0.02"), std::string::npos)
      << "the config's voxel size was not used";
  // run-task takes its scene from a Kubernetes Indexed Job's index when --index is not given.
  const CliResult task =
      testing::RunShell("JOB_COMPLETION_INDEX=0 " + testing::Quote(testing::CliBinary()) +
                        " batch run-task " + testing::Quote(Dataset().string()) + " --stage label");
  EXPECT_EQ(task.exit_code, 0) << task.err;
  EXPECT_NE(task.err.find("c1: label is up to date"), std::string::npos) << task.err;
  EXPECT_EQ(RunCli({"batch", "status", (work_.path() / "none").string()}).exit_code, 2);

  // Captures are often deleted once imported: the scene stays as imported and labels again.
  const fs::path gone = work_.path() / "gone";
  testing::CopyTree(Captures() / "c3", gone);
  const fs::path other = work_.path() / "other";
  EXPECT_EQ(RunCli({"batch", gone.string(), "--out", other.string()}).exit_code, 0);
  fs::remove_all(gone);
  const fs::path boxes = other / "gone" / "annotations.json";
  nlohmann::json a = ReadJson(boxes);
  a["bounding_boxes"][0]["position"][0] =
      a["bounding_boxes"][0]["position"][0].get<double>() + 0.01;
  testing::WriteText(boxes, a.dump());
  const CliResult rerun = RunCli({"batch", "--out", other.string()});
  EXPECT_EQ(rerun.exit_code, 0) << rerun.err;
  EXPECT_NE(rerun.err.find("label     gone done"), std::string::npos) << rerun.err;
  const CliResult st = RunCli({"batch", "status", other.string(), "--json"});
  const nlohmann::json status = nlohmann::json::parse(st.out);
  EXPECT_EQ(status["scenes"][0]["stages"]["import"]["state"], "done");
  EXPECT_NE(status["scenes"][0]["stages"]["import"]["detail"].get<std::string>().find(
                "capture folder not found"),
            std::string::npos);
  EXPECT_EQ(RunCli({"batch", "--out", Dataset().string(), "--stages", "fuse"}).exit_code, 2);
}

// `batch status` through the command on twelve scenes put by hand in every state: done, stale,
// failed (with its error), running (a live local process, and a Slurm task), interrupted,
// queued (Slurm), pending and awaiting annotation; a stand-in `squeue` plays the cluster.
TEST(BatchStatusCli, TwelveScenesInEveryState) {
  TempDir dir;
  const BatchLayout layout(dir / "ds");
  const BatchConfig config = DefaultBatchConfig();
  std::vector<BatchScene> scenes;
  for (int i = 1; i <= 12; ++i) {
    const std::string name = (i < 10 ? "s0" : "s") + std::to_string(i);
    const fs::path capture = dir / "captures" / name;
    testing::WriteText(capture / "frames.csv", "timestamp,frame\n");
    scenes.push_back({name, capture});
  }
  WriteBatchScenes(layout, scenes);
  FileHashCache cache;
  auto task = [&](int i, Stage stage) { return SceneTask(layout, config, scenes[i - 1], stage); };
  auto stamp = [&](int i, Stage stage, const std::string& fingerprint) {
    Stamp s;
    s.stage = StageName(stage);
    s.fingerprint = fingerprint;
    s.time = UtcNow();
    WriteStamp(SceneLayout(layout.dataset / scenes[i - 1].name).Stamp(StageName(stage)), s);
  };
  auto name = [&](int i) { return scenes[i - 1].name; };
  stamp(1, Stage::kImport, *task(1, Stage::kImport).InputFingerprint(&cache));  // done
  stamp(2, Stage::kImport, "an older fingerprint");                             // stale
  WriteTaskFailure(
      layout.TaskFailed(name(3), "import"),
      {"frames.csv: line 3: expected 9 fields", *task(3, Stage::kImport).InputFingerprint(&cache),
       2, UtcNow(), HostName(), ""});
  WriteTaskRunning(layout.TaskRunning(name(4), "import"),
                   {static_cast<long long>(::getpid()), HostName(), "", UtcNow()});
  WriteTaskRunning(layout.TaskRunning(name(5), "import"), {999999999, HostName(), "", UtcNow()});
  // s06 and s07 wait and run in Slurm's import array, job 101.
  testing::WriteText(layout.SlurmJobs(), R"({"jobs": {"import": "101"}})");
  const fs::path bin = dir / "bin";
  testing::WriteText(bin / "squeue", "#!/bin/sh\nprintf '101|5|PENDING\\n101|6|RUNNING\\n'\n");
  fs::permissions(bin / "squeue", fs::perms::owner_all);
  // s09-s11 are integrated: s09 has no annotations.json, s10 one without boxes, s11 a box and a
  // failed label.
  for (int i : {9, 10, 11}) {
    const SceneLayout scene(layout.dataset / name(i));
    testing::WriteText(scene.FramesCsv(), "timestamp,frame\n");
    testing::WriteText(scene.IntegratedMesh(), "ply");
  }
  testing::WriteText(SceneLayout(layout.dataset / name(10)).Annotations(),
                     R"({"bounding_boxes": []})");
  testing::WriteText(SceneLayout(layout.dataset / name(11)).Annotations(),
                     R"({"bounding_boxes": [{"class_id": 0, "position": [0, 0, 0],
                          "dimensions": [0.1, 0.1, 0.1],
                          "orientation": {"w": 1, "x": 0, "y": 0, "z": 0}}]})");
  WriteTaskFailure(
      layout.TaskFailed(name(11), "label"),
      {"label: boxes.json: expected a box", *task(11, Stage::kLabel).InputFingerprint(&cache), 2,
       UtcNow(), HostName(), ""});

  const std::string status = "PATH=" + testing::Quote(bin.string()) + ":$PATH " +
                             testing::Quote(testing::CliBinary()) + " batch status " +
                             testing::Quote(layout.dataset.string());
  const CliResult table = testing::RunShell(status);
  ASSERT_EQ(table.exit_code, 0) << table.err;
  const CliResult json = testing::RunShell(status + " --json");
  ASSERT_EQ(json.exit_code, 0) << json.err;
  const nlohmann::json j = nlohmann::json::parse(json.out);
  ASSERT_EQ(j["scenes"].size(), 12u);
  auto state = [&](int i, const char* stage) {
    return j["scenes"][i - 1]["stages"][stage]["state"].get<std::string>();
  };
  EXPECT_EQ(state(1, "import"), "done");
  EXPECT_EQ(state(2, "import"), "stale");
  EXPECT_EQ(state(3, "import"), "failed");
  EXPECT_EQ(state(4, "import"), "running");
  EXPECT_EQ(state(5, "import"), "failed");
  EXPECT_EQ(state(6, "import"), "queued");
  EXPECT_EQ(state(7, "import"), "running");
  EXPECT_EQ(state(8, "import"), "pending");
  EXPECT_EQ(state(9, "label"), "awaiting annotation");
  EXPECT_EQ(state(10, "label"), "awaiting annotation");
  EXPECT_EQ(state(11, "label"), "failed");
  EXPECT_EQ(state(12, "label"), "pending");
  const nlohmann::json& imports = j["counts"]["import"];
  EXPECT_EQ(imports["done"], 1);
  EXPECT_EQ(imports["stale"], 1);
  EXPECT_EQ(imports["failed"], 2);
  EXPECT_EQ(imports["running"], 2);
  EXPECT_EQ(imports["queued"], 1);
  EXPECT_EQ(imports["pending"], 5);
  EXPECT_EQ(j["counts"]["label"]["awaiting annotation"], 2);
  EXPECT_EQ(j["counts"]["label"]["failed"], 1);
  EXPECT_TRUE(j["failed"].get<bool>());
  // The table: a row per scene, and the failures with their first lines.
  for (int i = 1; i <= 12; ++i) EXPECT_NE(table.out.find(name(i)), std::string::npos) << table.out;
  EXPECT_NE(table.out.find("s03 import: frames.csv: line 3: expected 9 fields"), std::string::npos)
      << table.out;
  EXPECT_NE(table.out.find("s11 label: label: boxes.json: expected a box"), std::string::npos)
      << table.out;
  EXPECT_NE(table.out.find("awaiting annotation"), std::string::npos);
  EXPECT_NE(table.out.find("queued"), std::string::npos);
}

}  // namespace
}  // namespace scenelabel

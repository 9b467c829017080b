// What a kill -9 or a full disk leaves behind, at every step where a writer of user data could
// be stopped (util/fault.h names the steps; SCENELABEL_KILL_AT makes the process SIGKILL itself
// there). After each: annotations.json is the previous or the new version, never torn, and so is
// its .bak; the studio offers the autosave; the previous labels/ and scene/ stay readable; check
// passes. A full disk (a file size limit, `ulimit -f`, which fails writes as ENOSPC would) gives
// one line naming the file, exit 2, and keeps the previous outputs.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <functional>
#include <nlohmann/json.hpp>

#include "scenelabel/io/annotations.h"
#include "scenelabel/io/label_files.h"
#include "scenelabel/io/poses.h"
#include "scenelabel/io/scene_layout.h"
#include "scenelabel/studio/document.h"
#include "scenelabel/util/error.h"
#include "scenelabel/util/text.h"
#include "testing/testing.h"

namespace scenelabel {
namespace {
namespace fs = std::filesystem;
using testing::CliResult;
using testing::RunCli;
using testing::RunShell;
using testing::TempDir;

const char* const kAtomicSteps[] = {"atomic-write.temp-written", "atomic-write.backup-kept",
                                    "atomic-write.renamed"};

// Runs `work` in a child process with SCENELABEL_KILL_AT=step; expects the child to die by
// SIGKILL there.
void RunKilledAt(const std::string& step, const std::function<void()>& work) {
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    ::setenv("SCENELABEL_KILL_AT", step.c_str(), 1);
    try {
      work();
    } catch (...) {
      std::_Exit(3);
    }
    std::_Exit(0);  // the step was never reached
  }
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL) << step << ": status " << status;
}

// A scene folder with an annotations.json holding `boxes` boxes.
Annotations Boxes(int boxes) {
  Annotations a;
  for (int k = 0; k < boxes; ++k) {
    BoxAnnotation b;
    b.class_id = 0;
    b.box.center = {0.1 * k, 0, 1};
    b.box.dimensions = {0.1, 0.1, 0.1};
    a.boxes.push_back(b);
  }
  return a;
}

int BoxesIn(const fs::path& file) { return static_cast<int>(ReadAnnotations(file).boxes.size()); }

TEST(KillStudio, SaveLeavesThePreviousOrTheNewFileAtEveryStep) {
  for (const char* step : kAtomicSteps) {
    TempDir dir;
    WriteAnnotations(dir / "annotations.json", Boxes(1));  // v1
    WriteAnnotations(dir / "annotations.json", Boxes(2));  // v2, v1 kept as .bak
    RunKilledAt(step, [&] {
      AnnotationDocument doc(dir.path());
      doc.Edit("add", Boxes(3), {});
      doc.Save();
    });
    const int now = BoxesIn(dir / "annotations.json");
    EXPECT_TRUE(now == 2 || now == 3) << step << ": " << now;
    const int bak = BoxesIn(dir / "annotations.json.bak");
    EXPECT_TRUE(bak == 1 || bak == 2) << step << ": " << bak;
    EXPECT_TRUE(now == 2 || bak == 2) << step << ": the previous version is lost";
    AnnotationDocument reopened(dir.path());  // and the studio opens it
    EXPECT_EQ(static_cast<int>(reopened.annotations().boxes.size()), now);
  }
}

TEST(KillStudio, AutosaveIsWholeAndOfferedAfterAKillAtEveryStep) {
  for (const char* step : kAtomicSteps) {
    TempDir dir;
    WriteAnnotations(dir / "annotations.json", Boxes(1));
    // An earlier autosave (two boxes) is on disk when the next one (three) is killed.
    {
      AnnotationDocument doc(dir.path());
      doc.Edit("add", Boxes(2), {});
      ASSERT_TRUE(doc.MaybeAutosave(100.0, 0.0));
    }
    fs::last_write_time(dir / "annotations.json",
                        fs::last_write_time(dir / "annotations.json") - std::chrono::seconds(10));
    RunKilledAt(step, [&] {
      AnnotationDocument doc(dir.path());
      doc.Edit("add", Boxes(3), {});
      doc.MaybeAutosave(100.0, 0.0);
    });
    EXPECT_EQ(BoxesIn(dir / "annotations.json"), 1) << step;
    AnnotationDocument reopened(dir.path());
    ASSERT_TRUE(reopened.HasNewerAutosave()) << step;
    reopened.RestoreAutosave();
    const int restored = static_cast<int>(reopened.annotations().boxes.size());
    EXPECT_TRUE(restored == 2 || restored == 3) << step << ": " << restored;
  }
}

// The label and integrate kills share one small scene, labelled once.
class KillE2E : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir();
    setup_error_ = testing::MakeSynthScene(dir_->path(), 6, 30, {{"label", "--no-refine", "-q"}});
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  fs::path Scene() {
    EXPECT_TRUE(setup_error_.empty()) << setup_error_;
    const fs::path to = work_.path() / "ds" / "cap";
    testing::CopyTree(dir_->path() / "ds" / "cap", to);
    fs::copy_file(dir_->path() / "ds" / "metadata.json", work_.path() / "ds" / "metadata.json");
    return to;
  }
  // Runs the CLI with SCENELABEL_KILL_AT=step and expects it killed.
  static void ExpectKilled(const std::string& step, const std::vector<std::string>& args) {
    std::string command =
        "SCENELABEL_KILL_AT=" + step + " exec " + testing::Quote(testing::CliBinary());
    for (const std::string& a : args) command += " " + testing::Quote(a);
    const CliResult r = RunShell(command);
    EXPECT_TRUE(r.exit_code == -1 || r.exit_code == 137)
        << step << ": exit " << r.exit_code << " " << r.err;
  }
  static void ExpectCheckPasses(const fs::path& scene, const std::string& step) {
    const CliResult r = RunCli({"check", scene.string()});
    EXPECT_EQ(r.exit_code, 0) << step << ": " << r.err;
  }
  static TempDir* dir_;
  static std::string setup_error_;
  TempDir work_;
};
TempDir* KillE2E::dir_ = nullptr;
std::string KillE2E::setup_error_;

TEST_F(KillE2E, LabelKilledAtEveryStepKeepsReadableLabels) {
  const fs::path scene = Scene();
  const LabelsLayout labels = SceneLayout(scene).Labels();
  const size_t before = LabelledFrames(labels.root).size();
  ASSERT_EQ(before, 30u);
  for (const char* step : {"label.frame-written", "atomic-write.temp-written",
                           "staged-dir.before-commit", "staged-dir.exchanged"}) {
    ExpectKilled(step, {"label", scene.string(), "--every", "10", "--no-refine", "-q"});
    const size_t now = LabelledFrames(labels.root).size();
    EXPECT_TRUE(now == before || now == 3u) << step << ": " << now << " frames";
    EXPECT_FALSE(ReadInstancesJson(labels.InstancesJson()).empty()) << step;
    ReadBbox2dCsv(labels.Bbox2dCsv(LabelledFrames(labels.root).front().stem));
    ExpectCheckPasses(scene, step);
    const CliResult r = RunCli({"export", scene.string(), "--format", "coco", "--out",
                                (work_.path() / (std::string("coco-") + step)).string(), "-q"});
    EXPECT_EQ(r.exit_code, 0) << step << ": " << r.err;
  }
}

TEST_F(KillE2E, IntegrateKilledAtEveryStepKeepsTheScene) {
  const fs::path scene = Scene();
  const SceneLayout layout(scene);
  for (const char* step : {"integrate.fused", "atomic-write.temp-written",
                           "staged-dir.before-commit", "staged-dir.exchanged"}) {
    ExpectKilled(step, {"integrate", scene.string(), "-q"});
    EXPECT_EQ(ReadTrajectoryLog(layout.TrajectoryLog()).size(), 30u) << step;
    EXPECT_TRUE(fs::exists(layout.IntegratedMesh())) << step;
    ExpectCheckPasses(scene, step);
  }
  // A leftover staging folder from those kills is never taken for a scene.
  EXPECT_EQ(ScenesIn(scene.parent_path()).size(), 1u);
}

TEST_F(KillE2E, FullDiskFailsWithOneLineAndKeepsThePreviousOutputs) {
  const fs::path scene = Scene();
  const std::string report = ReadTextFile(SceneLayout(scene).Labels().Report());
  const std::string log = ReadTextFile(SceneLayout(scene).TrajectoryLog());
  // ulimit -f counts 1 KiB blocks: 16 KiB holds every frame file but not the meshes.
  auto limited = [&](const std::vector<std::string>& args) {
    std::string command = "ulimit -f 16; exec " + testing::Quote(testing::CliBinary());
    for (const std::string& a : args) command += " " + testing::Quote(a);
    return RunShell(command);
  };
  CliResult r = limited({"label", scene.string(), "--every", "10"});
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("File too large"), std::string::npos) << r.err;
  EXPECT_EQ(ReadTextFile(SceneLayout(scene).Labels().Report()), report);
  r = limited({"integrate", scene.string()});
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find(".ply"), std::string::npos) << r.err;
  EXPECT_EQ(ReadTextFile(SceneLayout(scene).TrajectoryLog()), log);
  ExpectCheckPasses(scene, "full disk");
  // The studio's save: the previous annotations.json stays.
  const std::string annotations = ReadTextFile(SceneLayout(scene).Annotations());
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    ::signal(SIGXFSZ, SIG_IGN);
    const rlimit limit{64, 64};
    ::setrlimit(RLIMIT_FSIZE, &limit);
    try {
      AnnotationDocument doc(scene);
      doc.Edit("add", Boxes(40), {});
      doc.Save();
    } catch (const InputError& e) {
      std::_Exit(std::string(e.what()).find("annotations.json") != std::string::npos ? 2 : 4);
    }
    std::_Exit(0);
  }
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 2) << status;
  EXPECT_EQ(ReadTextFile(SceneLayout(scene).Annotations()), annotations);
}

}  // namespace
}  // namespace scenelabel

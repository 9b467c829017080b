// `scenelabel batch --engine slurm` on a real one-node Slurm cluster that the test starts
// (scripts/slurm-local.sh: munged, slurmctld, slurmd as root) and stops, even when it fails:
// the same bytes as the local engine, a scancelled task redone by the rerun, and --dry-run.
// Skipped with a message where there is no Slurm or no root.
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <nlohmann/json.hpp>
#include <thread>

#include "scenelabel/io/scene_layout.h"
#include "scenelabel/util/text.h"
#include "testing/testing.h"

namespace scenelabel {
namespace {
namespace fs = std::filesystem;
using testing::CliResult;
using testing::Quote;
using testing::RunCli;
using testing::RunShell;
using testing::TempDir;

// Files of two trees that differ, leaving out the reports (timings, hosts).
std::vector<std::string> Differences(const fs::path& a, const fs::path& b) {
  std::vector<std::string> diff;
  for (const auto& e : fs::recursive_directory_iterator(a)) {
    if (!e.is_regular_file()) continue;
    const std::string name = e.path().filename().string();
    if (name.find("_report.json") != std::string::npos) continue;
    const fs::path rel = fs::relative(e.path(), a);
    if (!fs::exists(b / rel) || ReadTextFile(e.path()) != ReadTextFile(b / rel))
      diff.push_back(rel.string());
  }
  return diff;
}

class SlurmE2E : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    if (::geteuid() != 0 || RunShell("command -v slurmctld munged sbatch").exit_code != 0) return;
    dir_ = new TempDir();
    // A port of our own, so that a cluster the user runs is left alone.
    const std::string port = std::to_string(20000 + ::getpid() % 20000);
    const std::string env = "SLURM_LOCAL_DIR=" + Quote((dir_->path() / "slurm").string()) +
                            " SLURM_LOCAL_PORT=" + port + " ";
    stop_ = env + Quote((testing::SourceDir() / "scripts" / "slurm-local.sh").string()) + " stop";
    const CliResult r = RunShell(
        env + Quote((testing::SourceDir() / "scripts" / "slurm-local.sh").string()) + " start");
    start_error_ = r.exit_code == 0 ? "" : r.err + r.out;
    const std::string line(Trim(r.out));
    if (r.exit_code == 0 && line.rfind("export SLURM_CONF=", 0) == 0)
      ::setenv("SLURM_CONF", line.substr(18).c_str(), 1);
  }
  static void TearDownTestSuite() {
    if (!stop_.empty()) RunShell(stop_);
    delete dir_;
    dir_ = nullptr;
  }
  void SetUp() override {
    if (!dir_) GTEST_SKIP() << "needs root and Slurm (slurm-wlm, munge: make deps)";
    ASSERT_TRUE(start_error_.empty()) << start_error_;
  }
  static fs::path Captures() {
    std::vector<std::vector<std::string>> runs;
    for (int seed : {1, 2, 3}) {
      runs.push_back({"synth", "@DIR@/c" + std::to_string(seed), "--seed", std::to_string(seed),
                      "--frames", "20", "--width", "160", "--height", "120", "--depth-width", "128",
                      "--depth-height", "96", "-q"});
    }
    const std::string error = testing::RunCliCached(dir_->path() / "caps", runs);
    EXPECT_TRUE(error.empty()) << error;
    return dir_->path() / "caps";
  }
  static std::vector<std::string> Batch(const fs::path& ds, std::vector<std::string> extra) {
    std::vector<std::string> args = {"batch"};
    for (const char* c : {"c1", "c2", "c3"}) args.push_back((Captures() / c).string());
    args.insert(args.end(), {"--out", ds.string()});
    args.insert(args.end(), extra.begin(), extra.end());
    return args;
  }

  static TempDir* dir_;
  static std::string stop_, start_error_;
  TempDir work_;
};
TempDir* SlurmE2E::dir_ = nullptr;
std::string SlurmE2E::stop_;
std::string SlurmE2E::start_error_;

TEST_F(SlurmE2E, SameBytesAsLocalAndAScancelledTaskIsRedone) {
  const fs::path local = work_.path() / "local", slurm = work_.path() / "slurm";
  CliResult r = RunCli(Batch(local, {}));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = RunCli(Batch(slurm, {"--engine", "slurm", "--wait"}));
  ASSERT_EQ(r.exit_code, 0) << r.err << r.out;
  EXPECT_NE(r.out.find("submitted import"), std::string::npos) << r.out;
  for (const char* scene : {"c1", "c2", "c3"}) {
    EXPECT_EQ(Differences(local / scene / "labels", slurm / scene / "labels"),
              std::vector<std::string>{})
        << scene;
    const nlohmann::json stamp =
        nlohmann::json::parse(ReadTextFile(SceneLayout(slurm / scene).Stamp("integrate")));
    EXPECT_FALSE(stamp["job"].get<std::string>().empty()) << "no Slurm job in the stamp";
  }
  EXPECT_EQ(Differences(local / "export", slurm / "export"), std::vector<std::string>{});

  // A rerun on a second dataset: scancel the first integrate task while it runs.
  const fs::path again = work_.path() / "again";
  r = RunCli(Batch(again, {"--engine", "slurm"}));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json jobs = nlohmann::json::parse(ReadTextFile(BatchLayout(again).SlurmJobs()));
  const std::string integrate = jobs["jobs"]["integrate"];
  bool cancelled = false;
  for (int i = 0; i < 600 && !cancelled; ++i) {
    const CliResult q = RunShell("squeue -h -r -o '%i %T' -j " + integrate);
    if (q.out.find(integrate + "_0 RUNNING") != std::string::npos) {
      cancelled = RunShell("scancel " + integrate + "_0").exit_code == 0;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  ASSERT_TRUE(cancelled) << "integrate task 0 never ran";
  for (int i = 0; i < 600; ++i) {
    if (RunShell("squeue -h -j " + integrate + "," + std::string(jobs["jobs"]["export"]))
            .out.empty())
      break;
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
  r = RunCli({"batch", "status", again.string(), "--json"});
  const nlohmann::json before = nlohmann::json::parse(r.out);
  EXPECT_NE(before["scenes"][0]["stages"]["integrate"]["state"], "done");
  EXPECT_EQ(before["scenes"][1]["stages"]["label"]["state"], "done");
  r = RunCli({"batch", "--out", again.string(), "--engine", "slurm", "--wait"});
  EXPECT_EQ(r.exit_code, 0) << r.err << r.out;
  r = RunCli({"batch", "status", again.string(), "--json"});
  const nlohmann::json after = nlohmann::json::parse(r.out);
  EXPECT_EQ(after["counts"]["label"]["done"], 3) << r.out;
  EXPECT_EQ(after["scenes"][1]["stages"]["import"]["stamp"]["time"],
            before["scenes"][1]["stages"]["import"]["stamp"]["time"])
      << "a finished import was redone";

  // --dry-run writes the scripts and submits nothing.
  const fs::path dry = work_.path() / "dry";
  r = RunCli(Batch(dry, {"--engine", "slurm", "--dry-run", "--throttle", "2"}));
  EXPECT_EQ(r.exit_code, 0) << r.err;
  const std::string script = ReadTextFile(BatchLayout(dry).SlurmScript("label"));
  EXPECT_NE(script.find("#SBATCH --array=0-2%2"), std::string::npos) << script;
  EXPECT_NE(script.find("run-task"), std::string::npos);
  EXPECT_FALSE(fs::exists(BatchLayout(dry).SlurmJobs()));
  // A subset keeps each scene's task id (its place in scenes.json) in every array.
  r = RunCli(
      {"batch", "--out", dry.string(), "--engine", "slurm", "--dry-run", "--scenes", "c1,c3"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(ReadTextFile(BatchLayout(dry).SlurmScript("integrate")).find("#SBATCH --array=0,2\n"),
            std::string::npos);
}

}  // namespace
}  // namespace scenelabel

#include "scenelabel/batch/stamp.h"

#include <unistd.h>

#include <cstdlib>
#include <ctime>
#include <fstream>
#include <nlohmann/json.hpp>

#include "scenelabel/batch/build_info.h"  // generated
#include "scenelabel/util/fs.h"

namespace scenelabel {
namespace fs = std::filesystem;
namespace {

std::optional<nlohmann::json> ReadJsonObject(const fs::path& path) {
  if (!fs::is_regular_file(path)) return std::nullopt;
  try {
    std::ifstream in(path);
    nlohmann::json j = nlohmann::json::parse(in);
    if (!j.is_object()) return std::nullopt;
    return j;
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

void WriteJsonObject(const fs::path& path, const nlohmann::json& j) {
  CreateDirectories(path.parent_path());
  WriteFileAtomic(path, j.dump(2) + "\n");
}

}  // namespace

std::optional<Stamp> ReadStamp(const fs::path& path) {
  const auto j = ReadJsonObject(path);
  if (!j) return std::nullopt;
  try {
    Stamp s;
    s.stage = j->at("stage").get<std::string>();
    s.fingerprint = j->at("fingerprint").get<std::string>();
    s.version = j->value("version", "");
    s.time = j->value("time", "");
    s.host = j->value("host", "");
    s.seconds = j->value("seconds", 0.0);
    s.job = j->value("job", "");
    return s;
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

void WriteStamp(const fs::path& path, const Stamp& s) {
  WriteJsonObject(path, {{"stage", s.stage},
                         {"fingerprint", s.fingerprint},
                         {"version", s.version},
                         {"time", s.time},
                         {"host", s.host},
                         {"seconds", s.seconds},
                         {"job", s.job}});
}

std::optional<TaskFailure> ReadTaskFailure(const fs::path& path) {
  const auto j = ReadJsonObject(path);
  if (!j) return std::nullopt;
  TaskFailure f;
  f.error = j->value("error", "");
  f.fingerprint = j->value("fingerprint", "");
  f.exit_code = j->value("exit_code", 1);
  f.time = j->value("time", "");
  f.host = j->value("host", "");
  f.job = j->value("job", "");
  return f;
}

void WriteTaskFailure(const fs::path& path, const TaskFailure& f) {
  WriteJsonObject(path, {{"error", f.error},
                         {"fingerprint", f.fingerprint},
                         {"exit_code", f.exit_code},
                         {"time", f.time},
                         {"host", f.host},
                         {"job", f.job}});
}

std::optional<TaskRunning> ReadTaskRunning(const fs::path& path) {
  const auto j = ReadJsonObject(path);
  if (!j) return std::nullopt;
  TaskRunning r;
  r.pid = j->value("pid", 0LL);
  r.host = j->value("host", "");
  r.job = j->value("job", "");
  r.time = j->value("time", "");
  return r;
}

void WriteTaskRunning(const fs::path& path, const TaskRunning& r) {
  WriteJsonObject(path, {{"pid", r.pid}, {"host", r.host}, {"job", r.job}, {"time", r.time}});
}

bool ProcessAlive(long long pid) {
  if (pid <= 0) return false;
  std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
  std::string text;
  if (!std::getline(stat, text)) return false;
  const size_t paren = text.rfind(')');  // the command name may hold spaces and parentheses
  return paren != std::string::npos && paren + 2 < text.size() && text[paren + 2] != 'Z' &&
         text[paren + 2] != 'X';
}

std::string UtcNow() {
  const std::time_t now = std::time(nullptr);
  std::tm utc{};
  gmtime_r(&now, &utc);
  char text[32];
  std::strftime(text, sizeof(text), "%Y-%m-%dT%H:%M:%SZ", &utc);
  return text;
}

std::string HostName() {
  char name[256] = {};
  if (::gethostname(name, sizeof(name) - 1) != 0) return "unknown";
  return name;
}

std::string VersionText() {
  const std::string commit = kBuildGitCommit;
  return std::string(kBuildVersion) + (commit.empty() ? "" : "+" + commit);
}

std::string SlurmJobOfThisProcess() {
  const char* array_job = std::getenv("SLURM_ARRAY_JOB_ID");
  const char* array_task = std::getenv("SLURM_ARRAY_TASK_ID");
  if (array_job && array_task) return std::string(array_job) + "_" + array_task;
  const char* job = std::getenv("SLURM_JOB_ID");
  return job ? job : "";
}

}  // namespace scenelabel

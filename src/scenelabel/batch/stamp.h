// A stage's stamp: written on success, it says which inputs (their fingerprint) the outputs were
// made from, by which version, when, where and how long it took. A task's running and failed
// records live beside its log in the dataset's .batch/tasks/<scene>/.
#pragma once

#include <filesystem>
#include <optional>
#include <string>

namespace scenelabel {

struct Stamp {
  std::string stage;
  std::string fingerprint;  // of the inputs (batch/fingerprint.h)
  std::string version;      // semver, with "+<commit>" when the build knew its git commit
  std::string time;         // UTC, ISO 8601
  std::string host;
  double seconds = 0;
  std::string job;  // Slurm job (array job_task) or empty
};

// The stamp at `path`, or nothing when it is missing or unreadable (a torn stamp is no stamp).
std::optional<Stamp> ReadStamp(const std::filesystem::path& path);
// Writes it atomically (creating the folder).
void WriteStamp(const std::filesystem::path& path, const Stamp& stamp);

// A task that failed: its error's first line and the fingerprint of the inputs it failed on.
struct TaskFailure {
  std::string error;
  std::string fingerprint;
  int exit_code = 1;
  std::string time, host, job;
};
std::optional<TaskFailure> ReadTaskFailure(const std::filesystem::path& path);
void WriteTaskFailure(const std::filesystem::path& path, const TaskFailure& failure);

// A task that runs now: its process, host and Slurm job.
struct TaskRunning {
  long long pid = 0;
  std::string host, job, time;
};
std::optional<TaskRunning> ReadTaskRunning(const std::filesystem::path& path);
void WriteTaskRunning(const std::filesystem::path& path, const TaskRunning& running);

// Whether a process of this host runs (a zombie, killed but not yet reaped, does not).
bool ProcessAlive(long long pid);

std::string UtcNow();       // 2026-12-15T13:14:05Z
std::string HostName();     // gethostname
std::string VersionText();  // kVersion[+commit]
// The Slurm job of this process ("<array job>_<task>" or "<job>"), empty outside Slurm.
std::string SlurmJobOfThisProcess();

}  // namespace scenelabel

// File-system helpers that keep user data safe: atomic file writes and staged output folders.
#pragma once

#include <filesystem>
#include <string>

namespace scenelabel {

// Writes `content` to `path` atomically: a temporary file in the same folder, flushed and fsynced,
// then renamed over `path`. When `keep_backup` is set and `path` exists, the previous version is
// kept as `<path>.bak`. Throws InputError naming the file when it cannot be written.
void WriteFileAtomic(const std::filesystem::path& path, const std::string& content,
                     bool keep_backup = false);

// Writes `content` to `path` without the temporary file and fsync: for files inside a StagedDir,
// whose rename makes the whole folder atomic. Throws InputError naming the file on failure.
void WriteTextFile(const std::filesystem::path& path, const std::string& content);

// A folder of outputs built beside its target and renamed into place, so that an interrupted run
// leaves either the old folder or none, never a half-written mix.
//
//   StagedDir staged(out / "scene_a", /*overwrite=*/false);  // throws if scene_a exists
//   WriteStuff(staged.path());
//   staged.Commit();  // renames into place; without Commit the destructor deletes the staging
class StagedDir {
 public:
  StagedDir(std::filesystem::path target, bool overwrite);
  ~StagedDir();
  StagedDir(const StagedDir&) = delete;
  StagedDir& operator=(const StagedDir&) = delete;

  // The folder to write into while staging.
  const std::filesystem::path& path() const { return staging_; }
  const std::filesystem::path& target() const { return target_; }

  // Moves the staging folder to the target (replacing an old target when overwrite was allowed).
  void Commit();

 private:
  std::filesystem::path target_;
  std::filesystem::path staging_;
  bool overwrite_ = false;
  bool committed_ = false;
};

// Creates `path` and its parents; throws InputError naming it when that fails.
void CreateDirectories(const std::filesystem::path& path);

}  // namespace scenelabel

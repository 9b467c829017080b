// Test helpers: temporary folders, fixture paths, running the CLI binary.
#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include "scenelabel/util/error.h"

namespace scenelabel::testing {

// A fresh folder under the system temp dir, removed with everything in it on destruction.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

// The repository root (SCENELABEL_SOURCE_DIR, else the one CMake configured).
std::filesystem::path SourceDir();
// tests/data in the repository.
std::filesystem::path TestDataDir();
// ../shared/data/real next to the repository; empty when absent.
std::filesystem::path SharedRealDataDir();

struct CliResult {
  int exit_code = -1;
  std::string out;  // stdout
  std::string err;  // stderr
};
// Runs build/bin/scenelabel with the arguments (each shell-quoted).
CliResult RunCli(const std::vector<std::string>& args);
// The scenelabel binary the tests run (SCENELABEL_BIN, else the one CMake built).
std::string CliBinary();
// Runs a command line through the shell (arguments already quoted; see Quote).
CliResult RunShell(const std::string& command);
std::string Quote(const std::string& argument);

// Expects a bad-input failure: exit status 2 and a last stderr line "scenelabel: error: ..."
// that names `file` and contains `fragment`.
void ExpectInputError(const CliResult& result, const std::string& file,
                      const std::string& fragment);

// Runs the command lines with "@DIR@" in their arguments replaced by a folder, and copies that
// folder's contents into `dir`. ctest runs every test in its own process, so the runs are done
// once per binary and command lines, in the build's test cache (SCENELABEL_TEST_CACHE; "off"
// runs them in `dir` every time), under a lock. Returns the stderr of the runs that failed
// (empty when all succeeded); a failed result is not cached.
std::string RunCliCached(const std::filesystem::path& dir,
                         const std::vector<std::vector<std::string>>& runs);

// `synth` a small capture (320x240 colour, default depth) into <dir>/cap, import it into <dir>/ds
// and integrate it at 1 cm voxels; `extra` commands run after, each with <dir>/ds appended
// (RunCliCached). Returns the stderr of the runs that failed; the scene is <dir>/ds/cap.
std::string MakeSynthScene(const std::filesystem::path& dir, int seed, int frames,
                           const std::vector<std::vector<std::string>>& extra = {});

// The field an OptionError from options.Validate() names; empty when the options pass.
template <class Options>
std::string FieldRejected(const Options& options) {
  try {
    options.Validate();
  } catch (const OptionError& e) {
    return e.field();
  }
  return "";
}

// Sets field `column` of line `line` (0-based, the header is line 0) of a comma-separated file.
void ReplaceCsvField(const std::filesystem::path& path, size_t line, size_t column,
                     const std::string& value);

// Writes text to a file (creating parent folders).
void WriteText(const std::filesystem::path& path, const std::string& text);
// Copies a folder recursively.
void CopyTree(const std::filesystem::path& from, const std::filesystem::path& to);

}  // namespace scenelabel::testing

// Skips the test with a clear message when ../shared/data is not there.
#define SL_REQUIRE_SHARED_DATA(subdir)                                                     \
  do {                                                                                     \
    if (::scenelabel::testing::SharedRealDataDir().empty() ||                              \
        !std::filesystem::exists(::scenelabel::testing::SharedRealDataDir() / (subdir))) { \
      GTEST_SKIP() << "../shared/data/real/" << (subdir)                                   \
                   << " is not present; this test needs the shared real-data excerpts";    \
    }                                                                                      \
  } while (0)

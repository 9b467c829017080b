#include "testing/testing.h"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/file.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <random>
#include <sstream>

#include "scenelabel/util/text.h"

namespace scenelabel::testing {
namespace fs = std::filesystem;

void ExpectInputError(const CliResult& r, const std::string& file, const std::string& fragment) {
  EXPECT_EQ(r.exit_code, 2) << r.err;
  std::string last;
  std::istringstream lines(r.err);
  for (std::string line; std::getline(lines, line);)
    if (!line.empty()) last = line;
  ASSERT_FALSE(last.empty()) << "no error line";
  EXPECT_EQ(last.rfind("scenelabel: error: ", 0), 0u) << r.err;
  EXPECT_NE(last.find(file), std::string::npos) << last;
  EXPECT_NE(last.find(fragment), std::string::npos) << last;
}

TempDir::TempDir() {
  std::random_device rd;
  path_ = fs::temp_directory_path() /
          ("scenelabel-test-" + std::to_string(::getpid()) + "-" + std::to_string(rd()));
  fs::create_directories(path_);
}

TempDir::~TempDir() {
  std::error_code ec;
  fs::remove_all(path_, ec);
}

fs::path SourceDir() {
  const char* dir = std::getenv("SCENELABEL_SOURCE_DIR");
  return dir != nullptr ? fs::path(dir) : fs::path(SCENELABEL_DEFAULT_SOURCE_DIR);
}

fs::path TestDataDir() { return SourceDir() / "tests" / "data"; }

fs::path SharedRealDataDir() {
  const fs::path dir = SourceDir().parent_path() / "shared" / "data" / "real";
  return fs::is_directory(dir) ? dir : fs::path();
}

namespace {
std::string QuoteArg(const std::string& arg) {
  std::string out = "'";
  for (char c : arg) {
    if (c == '\'')
      out += "'\\''";
    else
      out += c;
  }
  return out + "'";
}
std::string Slurp(const fs::path& path) {
  std::ifstream in(path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}
}  // namespace

std::string CliBinary() {
  const char* bin = std::getenv("SCENELABEL_BIN");
  return bin != nullptr ? bin : SCENELABEL_DEFAULT_BIN;
}

std::string Quote(const std::string& argument) { return QuoteArg(argument); }

CliResult RunCli(const std::vector<std::string>& args) {
  std::string command = Quote(CliBinary());
  for (const std::string& a : args) command += " " + Quote(a);
  return RunShell(command);
}

CliResult RunShell(const std::string& shell_command) {
  std::string command = shell_command;
  TempDir capture;
  command += " >" + Quote((capture / "out").string()) + " 2>" + Quote((capture / "err").string()) +
             " </dev/null";
  const int status = std::system(command.c_str());
  CliResult result;
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  result.out = Slurp(capture / "out");
  result.err = Slurp(capture / "err");
  return result;
}

namespace {

// Replaces every "@DIR@" in the arguments by `dir`.
std::vector<std::vector<std::string>> InDir(const std::vector<std::vector<std::string>>& runs,
                                            const fs::path& dir) {
  std::vector<std::vector<std::string>> out = runs;
  for (auto& args : out) {
    for (std::string& a : args) {
      for (size_t at = a.find("@DIR@"); at != std::string::npos; at = a.find("@DIR@"))
        a.replace(at, 5, dir.string());
    }
  }
  return out;
}

// Runs each command line; the failed runs' stderr.
std::string RunAll(const std::vector<std::vector<std::string>>& runs) {
  std::string errors;
  for (const auto& args : runs) {
    const CliResult r = RunCli(args);
    if (r.exit_code != 0) errors += r.err;
  }
  return errors;
}

// FNV-1a of the text: names a cache entry.
std::string HashText(const std::string& text) {
  uint64_t h = 1469598103934665603ull;
  for (unsigned char c : text) h = (h ^ c) * 1099511628211ull;
  char hex[17];
  std::snprintf(hex, sizeof(hex), "%016llx", static_cast<unsigned long long>(h));
  return hex;
}

// What the runs' output depends on: the runs and the binary that makes it (size and mtime).
std::string RunsKey(const std::vector<std::vector<std::string>>& runs) {
  std::string key = CliBinary();
  for (const auto& args : runs) {
    key += "\n";
    for (const std::string& a : args) key += "|" + a;
  }
  std::error_code ec;
  key += "|" + std::to_string(fs::file_size(CliBinary(), ec));
  key += "|" + std::to_string(fs::last_write_time(CliBinary(), ec).time_since_epoch().count());
  return HashText(key);
}

}  // namespace

std::string RunCliCached(const fs::path& dir, const std::vector<std::vector<std::string>>& runs) {
  const char* cache_env = std::getenv("SCENELABEL_TEST_CACHE");
  const fs::path cache =
      cache_env != nullptr ? fs::path(cache_env) : fs::path(SCENELABEL_TEST_CACHE);
  if (cache.empty() || cache == "off") return RunAll(InDir(runs, dir));
  const std::string key = RunsKey(runs);
  const fs::path entry = cache / key;
  std::error_code ec;
  fs::create_directories(cache, ec);
  const int lock = ::open((cache / (key + ".lock")).c_str(), O_CREAT | O_RDWR | O_CLOEXEC, 0644);
  if (lock < 0) return RunAll(InDir(runs, dir));
  ::flock(lock, LOCK_EX);
  std::string errors;
  if (!fs::exists(entry)) {
    const fs::path partial = cache / (key + ".partial");
    fs::remove_all(partial, ec);
    fs::create_directories(partial, ec);
    errors = RunAll(InDir(runs, partial));
    if (errors.empty()) fs::rename(partial, entry);
  }
  ::flock(lock, LOCK_UN);
  ::close(lock);
  if (!errors.empty()) return errors;
  CopyTree(entry, dir);
  return "";
}

std::string MakeSynthScene(const fs::path& dir, int seed, int frames,
                           const std::vector<std::vector<std::string>>& extra) {
  std::vector<std::vector<std::string>> runs = {
      {"synth", "@DIR@/cap", "--seed", std::to_string(seed), "--frames", std::to_string(frames),
       "--width", "320", "--height", "240", "-q"},
      {"import", "@DIR@/cap", "--out", "@DIR@/ds", "-q"},
      {"integrate", "@DIR@/ds", "--voxel-size", "0.01", "-q"}};
  for (std::vector<std::string> args : extra) {
    args.push_back("@DIR@/ds");
    runs.push_back(args);
  }
  return RunCliCached(dir, runs);
}

void ReplaceCsvField(const fs::path& path, size_t line, size_t column, const std::string& value) {
  std::vector<std::string> lines = SplitLines(ReadTextFile(path));
  ASSERT_LT(line, lines.size()) << path;
  std::vector<std::string> fields = SplitFields(lines[line], ',');
  ASSERT_LT(column, fields.size()) << path << " line " << line;
  fields[column] = value;
  std::string row;
  for (size_t i = 0; i < fields.size(); ++i) row += (i ? "," : "") + fields[i];
  lines[line] = row;
  std::string text;
  for (const std::string& l : lines) text += l + "\n";
  WriteText(path, text);
}

void WriteText(const fs::path& path, const std::string& text) {
  if (path.has_parent_path()) fs::create_directories(path.parent_path());
  std::ofstream out(path, std::ios::binary);
  out << text;
}

void CopyTree(const fs::path& from, const fs::path& to) {
  fs::create_directories(to);
  fs::copy(from, to, fs::copy_options::recursive | fs::copy_options::overwrite_existing);
}

}  // namespace scenelabel::testing

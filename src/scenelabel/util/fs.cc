#include "scenelabel/util/fs.h"

#include <fcntl.h>
#include <stdio.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <random>

#include "scenelabel/util/error.h"
#include "scenelabel/util/fault.h"

namespace fs = std::filesystem;

namespace scenelabel {
namespace {

std::string UniqueSuffix() {
  static thread_local std::mt19937_64 rng(std::random_device{}() ^
                                          static_cast<unsigned>(::getpid()));
  return std::to_string(::getpid()) + "-" + std::to_string(rng() % 1000000000ULL);
}

void WriteAll(int fd, const std::string& content, const fs::path& path) {
  size_t written = 0;
  while (written < content.size()) {
    const ssize_t n = ::write(fd, content.data() + written, content.size() - written);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw InputError(path.string(), "", std::string("write failed: ") + std::strerror(errno));
    }
    written += static_cast<size_t>(n);
  }
}

// Keeps the current `path` as `<path>.bak`, never torn: a hard link to the current file (or, where
// the file system has none, a fsynced copy) made under a temporary name and renamed over the old
// .bak, so .bak is always a whole previous version.
void KeepBackup(const fs::path& path, const fs::path& temp) {
  const fs::path bak = path.string() + ".bak";
  const fs::path bak_temp =
      path.parent_path() / ("." + path.filename().string() + ".bak-" + UniqueSuffix());
  std::error_code ec;
  fs::create_hard_link(path, bak_temp, ec);
  if (ec) {
    ec.clear();
    fs::copy_file(path, bak_temp, fs::copy_options::overwrite_existing, ec);
    if (!ec) {
      const int fd = ::open(bak_temp.c_str(), O_RDONLY | O_CLOEXEC);
      if (fd >= 0) {
        ::fsync(fd);
        ::close(fd);
      }
    }
  }
  if (!ec) fs::rename(bak_temp, bak, ec);
  if (ec) {
    ::unlink(bak_temp.c_str());
    ::unlink(temp.c_str());
    throw InputError(bak.string(), "", "cannot keep the previous version: " + ec.message());
  }
}

}  // namespace

void WriteTextFile(const fs::path& path, const std::string& content) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) {
    throw InputError(path.string(), "", std::string("cannot be written: ") + std::strerror(errno));
  }
  try {
    WriteAll(fd, content, path);
  } catch (...) {
    ::close(fd);
    throw;
  }
  if (::close(fd) != 0) {
    throw InputError(path.string(), "", std::string("cannot be written: ") + std::strerror(errno));
  }
}

void WriteFileAtomic(const fs::path& path, const std::string& content, bool keep_backup) {
  const fs::path folder = path.has_parent_path() ? path.parent_path() : fs::path(".");
  const fs::path temp = folder / ("." + path.filename().string() + ".tmp-" + UniqueSuffix());
  const int fd = ::open(temp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) {
    throw InputError(path.string(), "", std::string("cannot be written: ") + std::strerror(errno));
  }
  try {
    WriteAll(fd, content, path);
    if (::fsync(fd) != 0) {
      throw InputError(path.string(), "", std::string("fsync failed: ") + std::strerror(errno));
    }
  } catch (...) {
    ::close(fd);
    ::unlink(temp.c_str());
    throw;
  }
  if (::close(fd) != 0) {
    const std::string why = std::strerror(errno);
    ::unlink(temp.c_str());
    throw InputError(path.string(), "", "cannot be written: " + why);
  }
  KillPoint("atomic-write.temp-written");
  std::error_code ec;
  if (keep_backup && fs::exists(path)) KeepBackup(path, temp);
  KillPoint("atomic-write.backup-kept");
  fs::rename(temp, path, ec);
  if (ec) {
    ::unlink(temp.c_str());
    throw InputError(path.string(), "", "cannot be replaced: " + ec.message());
  }
  KillPoint("atomic-write.renamed");
  const int dir_fd = ::open(folder.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dir_fd >= 0) {
    ::fsync(dir_fd);
    ::close(dir_fd);
  }
}

StagedDir::StagedDir(fs::path target, bool overwrite)
    : target_(std::move(target)), overwrite_(overwrite) {
  if (fs::exists(target_) && !overwrite_) {
    throw InputError(target_.string(), "", "already exists (use --force to replace it)");
  }
  const fs::path parent = target_.has_parent_path() ? target_.parent_path() : fs::path(".");
  CreateDirectories(parent);
  staging_ = parent / ("." + target_.filename().string() + ".partial-" + UniqueSuffix());
  CreateDirectories(staging_);
}

StagedDir::~StagedDir() {
  if (!committed_) {
    std::error_code ec;
    fs::remove_all(staging_, ec);
  }
}

void StagedDir::Commit() {
  SL_CHECK(!committed_);
  KillPoint("staged-dir.before-commit");
  std::error_code ec;
  if (fs::exists(target_)) {
    SL_CHECK(overwrite_);
    // One atomic exchange: at every instant the target is the old or the new folder. What is left
    // under the staging name afterwards is the old one (removed below, or, after a kill, a hidden
    // leftover that ScenesIn never takes for a scene).
    if (::renameat2(AT_FDCWD, staging_.c_str(), AT_FDCWD, target_.c_str(), RENAME_EXCHANGE) == 0) {
      committed_ = true;
      KillPoint("staged-dir.exchanged");
      fs::remove_all(staging_, ec);
      return;
    }
    if (errno != EINVAL && errno != ENOSYS) {
      throw InputError(target_.string(), "",
                       std::string("cannot be replaced: ") + std::strerror(errno));
    }
    // A file system without RENAME_EXCHANGE: two renames, the old folder kept until the new one
    // is in place.
    const fs::path old =
        target_.parent_path() / ("." + target_.filename().string() + ".old-" + UniqueSuffix());
    fs::rename(target_, old, ec);
    if (ec) throw InputError(target_.string(), "", "cannot be replaced: " + ec.message());
    fs::rename(staging_, target_, ec);
    if (ec) {
      std::error_code restore;
      fs::rename(old, target_, restore);
      throw InputError(target_.string(), "", "cannot be created: " + ec.message());
    }
    committed_ = true;
    fs::remove_all(old, ec);
    return;
  }
  fs::rename(staging_, target_, ec);
  if (ec) throw InputError(target_.string(), "", "cannot be created: " + ec.message());
  committed_ = true;
}

void CreateDirectories(const fs::path& path) {
  std::error_code ec;
  fs::create_directories(path, ec);
  if (ec) throw InputError(path.string(), "", "cannot create folder: " + ec.message());
}

}  // namespace scenelabel

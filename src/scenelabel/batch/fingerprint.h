// Content fingerprints of a batch stage's inputs: SHA-256 (OpenSSL) over file contents and
// option text, never over modification times. A hash cache remembers each file's hash under its
// (size, mtime, inode), so an unchanged file is read once; in a copied dataset the cache misses,
// the files are read again and the fingerprints come out the same.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <utility>
#include <vector>

namespace scenelabel {

// Hex SHA-256 of some bytes.
std::string Sha256Hex(const std::string& bytes);

class FileHashCache {
 public:
  // Loads `cache_file` (a missing or unreadable one is an empty cache); empty path = no cache.
  explicit FileHashCache(std::filesystem::path cache_file = {});

  // Hex SHA-256 of the file's content; throws InputError naming it when it cannot be read.
  std::string Hash(const std::filesystem::path& file);
  // Writes the cache back (atomically) when it changed; a cache that cannot be written is dropped.
  void Save();

 private:
  struct Entry {
    uintmax_t size = 0;
    int64_t mtime_ns = 0;
    uint64_t inode = 0;
    std::string sha256;
  };
  std::filesystem::path path_;
  std::map<std::string, Entry> entries_;  // by absolute path
  bool changed_ = false;
};

// A stage's inputs as named entries, hashed in name order.
class Fingerprint {
 public:
  void AddText(const std::string& name, const std::string& value);
  // A file's content hash, or "absent".
  void AddFile(const std::string& name, const std::filesystem::path& file, FileHashCache* cache);
  // Every regular file below `dir` by relative path (hidden entries skipped), or "absent".
  void AddTree(const std::string& name, const std::filesystem::path& dir, FileHashCache* cache);
  // SHA-256 over the sorted entries.
  std::string Hex() const;

 private:
  std::vector<std::pair<std::string, std::string>> entries_;
};

}  // namespace scenelabel

#include "scenelabel/batch/fingerprint.h"

#include <openssl/evp.h>
#include <sys/stat.h>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>

#include "scenelabel/util/error.h"
#include "scenelabel/util/fs.h"

namespace scenelabel {
namespace fs = std::filesystem;
namespace {

// One SHA-256 computation (OpenSSL's EVP interface).
class Sha256 {
 public:
  Sha256() : ctx_(EVP_MD_CTX_new(), EVP_MD_CTX_free) {
    SL_CHECK(ctx_ && EVP_DigestInit_ex(ctx_.get(), EVP_sha256(), nullptr) == 1);
  }
  void Update(const void* data, size_t size) {
    SL_CHECK(EVP_DigestUpdate(ctx_.get(), data, size) == 1);
  }
  std::string Hex() {
    unsigned char digest[EVP_MAX_MD_SIZE];
    unsigned int length = 0;
    SL_CHECK(EVP_DigestFinal_ex(ctx_.get(), digest, &length) == 1);
    std::string hex;
    char byte[3];
    for (unsigned int i = 0; i < length; ++i) {
      std::snprintf(byte, sizeof(byte), "%02x", digest[i]);
      hex += byte;
    }
    return hex;
  }

 private:
  std::unique_ptr<EVP_MD_CTX, void (*)(EVP_MD_CTX*)> ctx_;
};

std::string HashFileContent(const fs::path& file) {
  std::FILE* f = std::fopen(file.c_str(), "rb");
  if (!f) throw InputError(file.string(), "", "cannot be read");
  Sha256 sha;
  std::vector<char> buffer(1 << 20);
  size_t n = 0;
  while ((n = std::fread(buffer.data(), 1, buffer.size(), f)) > 0) sha.Update(buffer.data(), n);
  const bool failed = std::ferror(f) != 0;
  std::fclose(f);
  if (failed) throw InputError(file.string(), "", "cannot be read");
  return sha.Hex();
}

bool Hidden(const fs::path& p) { return p.filename().string().rfind('.', 0) == 0; }

}  // namespace

std::string Sha256Hex(const std::string& bytes) {
  Sha256 sha;
  sha.Update(bytes.data(), bytes.size());
  return sha.Hex();
}

FileHashCache::FileHashCache(fs::path cache_file) : path_(std::move(cache_file)) {
  if (path_.empty() || !fs::exists(path_)) return;
  try {
    std::ifstream in(path_);
    const nlohmann::json j = nlohmann::json::parse(in);
    for (const auto& [file, e] : j.items()) {
      entries_[file] = {e.at("size").get<uintmax_t>(), e.at("mtime_ns").get<int64_t>(),
                        e.at("inode").get<uint64_t>(), e.at("sha256").get<std::string>()};
    }
  } catch (const std::exception&) {
    entries_.clear();  // a damaged cache only costs a re-read
  }
}

std::string FileHashCache::Hash(const fs::path& file) {
  struct stat st {};
  if (::stat(file.c_str(), &st) != 0) throw InputError(file.string(), "", "cannot be read");
  const std::string key = fs::absolute(file).lexically_normal().string();
  const int64_t mtime_ns =
      static_cast<int64_t>(st.st_mtim.tv_sec) * 1000000000 + st.st_mtim.tv_nsec;
  const auto it = entries_.find(key);
  if (it != entries_.end() && it->second.size == static_cast<uintmax_t>(st.st_size) &&
      it->second.mtime_ns == mtime_ns && it->second.inode == static_cast<uint64_t>(st.st_ino))
    return it->second.sha256;
  std::string sha = HashFileContent(file);
  entries_[key] = {static_cast<uintmax_t>(st.st_size), mtime_ns, static_cast<uint64_t>(st.st_ino),
                   sha};
  changed_ = true;
  return sha;
}

void FileHashCache::Save() {
  if (path_.empty() || !changed_) return;
  nlohmann::json j = nlohmann::json::object();
  for (const auto& [file, e] : entries_) {
    j[file] = {
        {"size", e.size}, {"mtime_ns", e.mtime_ns}, {"inode", e.inode}, {"sha256", e.sha256}};
  }
  try {
    fs::create_directories(path_.parent_path());
    WriteFileAtomic(path_, j.dump());
    changed_ = false;
  } catch (const std::exception&) {
    // The cache is an optimisation: the next run hashes again.
  }
}

void Fingerprint::AddText(const std::string& name, const std::string& value) {
  entries_.emplace_back(name, Sha256Hex(value));
}

void Fingerprint::AddFile(const std::string& name, const fs::path& file, FileHashCache* cache) {
  entries_.emplace_back(name, fs::is_regular_file(file) ? cache->Hash(file) : "absent");
}

void Fingerprint::AddTree(const std::string& name, const fs::path& dir, FileHashCache* cache) {
  if (!fs::is_directory(dir)) {
    entries_.emplace_back(name + "/", "absent");
    return;
  }
  std::vector<std::pair<std::string, fs::path>> files;
  for (auto it = fs::recursive_directory_iterator(dir); it != fs::recursive_directory_iterator();
       ++it) {
    if (Hidden(it->path())) {
      if (it->is_directory()) it.disable_recursion_pending();
      continue;
    }
    if (it->is_regular_file())
      files.emplace_back(fs::relative(it->path(), dir).generic_string(), it->path());
  }
  std::sort(files.begin(), files.end());
  entries_.emplace_back(name + "/", std::to_string(files.size()) + " files");
  for (const auto& [rel, path] : files) {
    std::string entry = name;
    entry += "/";
    entry += rel;
    entries_.emplace_back(std::move(entry), cache->Hash(path));
  }
}

std::string Fingerprint::Hex() const {
  std::vector<std::pair<std::string, std::string>> sorted = entries_;
  std::sort(sorted.begin(), sorted.end());
  std::string text;
  for (const auto& [name, hash] : sorted) {
    text += name;
    text += '\t';
    text += hash;
    text += '\n';
  }
  return Sha256Hex(text);
}

}  // namespace scenelabel

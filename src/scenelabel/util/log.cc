#include "scenelabel/util/log.h"

#include <atomic>
#include <cstdio>
#include <mutex>

namespace scenelabel {
namespace {
std::atomic<LogLevel> g_level{LogLevel::kNormal};
std::mutex g_mutex;
}  // namespace

void SetLogLevel(LogLevel level) { g_level = level; }
LogLevel GetLogLevel() { return g_level; }

void LogInfo(const std::string& message) {
  if (g_level == LogLevel::kQuiet) return;
  std::lock_guard<std::mutex> lock(g_mutex);
  std::fprintf(stderr, "scenelabel: %s\n", message.c_str());
}

void LogWarning(const std::string& message) {
  std::lock_guard<std::mutex> lock(g_mutex);
  std::fprintf(stderr, "scenelabel: warning: %s\n", message.c_str());
}

}  // namespace scenelabel

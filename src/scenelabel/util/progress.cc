#include "scenelabel/util/progress.h"

#include <unistd.h>

#include <cmath>
#include <cstdio>

#include "scenelabel/util/log.h"

namespace scenelabel {
namespace {
std::string FormatDuration(double seconds) {
  if (seconds < 0 || seconds > 1e7) return "--:--";
  const long s = std::lround(seconds);
  char buffer[32];
  if (s >= 3600) {
    std::snprintf(buffer, sizeof(buffer), "%ld:%02ld:%02ld", s / 3600, (s / 60) % 60, s % 60);
  } else {
    std::snprintf(buffer, sizeof(buffer), "%02ld:%02ld", s / 60, s % 60);
  }
  return buffer;
}
}  // namespace

Progress::Progress(std::string label, long long total, std::string unit)
    : label_(std::move(label)), unit_(std::move(unit)), total_(total) {
  enabled_ = GetLogLevel() != LogLevel::kQuiet;
  tty_ = ::isatty(STDERR_FILENO) != 0;
  start_ = last_draw_ = std::chrono::steady_clock::now();
}

Progress::~Progress() { Finish(); }

double Progress::ElapsedSeconds() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

void Progress::Advance(long long steps) {
  done_ += steps;
  if (!enabled_) return;
  const auto now = std::chrono::steady_clock::now();
  const double since_draw = std::chrono::duration<double>(now - last_draw_).count();
  if (since_draw < (tty_ ? 0.1 : 5.0)) return;
  std::unique_lock<std::mutex> lock(mutex_, std::try_to_lock);
  if (!lock.owns_lock()) return;
  last_draw_ = now;
  Draw(false);
}

void Progress::Finish() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (finished_) return;
  finished_ = true;
  // Work that finished within a second gets no progress output at all.
  if (enabled_ && ElapsedSeconds() >= 1.0) Draw(true);
}

void Progress::Draw(bool final_line) {
  const double elapsed = ElapsedSeconds();
  const long long done = done_;
  const double rate = elapsed > 0 ? done / elapsed : 0.0;
  char line[256];
  if (total_ > 0) {
    const double fraction = std::min(1.0, static_cast<double>(done) / total_);
    const double eta = rate > 0 ? (total_ - done) / rate : -1;
    if (tty_) {
      constexpr int kWidth = 30;
      std::string bar(kWidth, ' ');
      for (int i = 0; i < static_cast<int>(fraction * kWidth); ++i) bar[i] = '#';
      std::snprintf(line, sizeof(line), "\r%s [%s] %lld/%lld %s  %.1f %s/s  ETA %s", label_.c_str(),
                    bar.c_str(), done, total_, unit_.c_str(), rate, unit_.c_str(),
                    final_line ? FormatDuration(0).c_str() : FormatDuration(eta).c_str());
    } else {
      std::snprintf(line, sizeof(line), "%s: %lld/%lld %s (%.0f%%), %.1f %s/s, ETA %s",
                    label_.c_str(), done, total_, unit_.c_str(), 100.0 * fraction, rate,
                    unit_.c_str(), FormatDuration(final_line ? 0 : eta).c_str());
    }
  } else {
    std::snprintf(line, sizeof(line), "%s%s: %lld %s, %.1f %s/s", tty_ ? "\r" : "", label_.c_str(),
                  done, unit_.c_str(), rate, unit_.c_str());
  }
  std::fputs(line, stderr);
  if (!tty_ || final_line) {
    if (final_line && tty_) std::fprintf(stderr, " in %s", FormatDuration(elapsed).c_str());
    std::fputc('\n', stderr);
  }
  std::fflush(stderr);
}

}  // namespace scenelabel

// Progress reporting for work over a second: a bar with rate and ETA on a terminal, a plain line
// every few seconds when stderr is not a TTY, nothing when the log level is quiet.
#pragma once

#include <atomic>
#include <chrono>
#include <mutex>
#include <string>

namespace scenelabel {

class Progress {
 public:
  // `total` = number of steps (0 when unknown); `unit` names a step ("frames").
  Progress(std::string label, long long total, std::string unit = "frames");
  ~Progress();
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  // Records `steps` more steps done; thread-safe and cheap.
  void Advance(long long steps = 1);
  // Prints the final line (also done by the destructor).
  void Finish();

  long long done() const { return done_; }
  double ElapsedSeconds() const;

 private:
  void Draw(bool final_line);

  std::string label_;
  std::string unit_;
  long long total_ = 0;
  std::atomic<long long> done_{0};
  bool enabled_ = false;
  bool tty_ = false;
  bool finished_ = false;
  std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::time_point last_draw_;
  std::mutex mutex_;
};

}  // namespace scenelabel

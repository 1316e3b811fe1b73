#pragma once
// Progress reporting for long jobs. A job reports (done, total, stage) to a callback; front ends
// decide how to show it (the CLI draws a bar with an ETA on stderr, the GUI a progress widget).
#include <chrono>
#include <cstddef>
#include <functional>
#include <string>

namespace hmr {

struct Progress {
  std::size_t done = 0;
  std::size_t total = 0;
  std::string stage;
};

// Called from the worker thread; returning false asks the job to cancel.
using ProgressCallback = std::function<bool(const Progress&)>;

// A terminal progress bar with elapsed time and ETA, redrawn at most 10 times per second.
class ProgressBar {
 public:
  explicit ProgressBar(bool enabled = true);
  ~ProgressBar();
  ProgressBar(const ProgressBar&) = delete;
  ProgressBar& operator=(const ProgressBar&) = delete;

  bool update(const Progress& progress);
  ProgressCallback callback();
  void finish();

 private:
  using Clock = std::chrono::steady_clock;
  bool enabled_;
  bool drawn_ = false;
  std::string stage_;
  Clock::time_point stage_start_;
  Clock::time_point last_draw_;
};

// Formats seconds as "1h02m", "3m05s" or "12.3s".
std::string formatDuration(double seconds);

}  // namespace hmr

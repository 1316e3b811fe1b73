#include "hmr/core/progress.h"

#include <fmt/format.h>
#include <unistd.h>

#include <cstdio>

namespace hmr {

std::string formatDuration(double seconds) {
  if (seconds < 0) seconds = 0;
  if (seconds < 60) return fmt::format("{:.1f}s", seconds);
  const auto total = static_cast<long>(seconds + 0.5);
  if (total < 3600) return fmt::format("{}m{:02}s", total / 60, total % 60);
  return fmt::format("{}h{:02}m", total / 3600, (total % 3600) / 60);
}

ProgressBar::ProgressBar(bool enabled) : enabled_(enabled && ::isatty(STDERR_FILENO) != 0) {}

ProgressBar::~ProgressBar() {
  finish();
}

bool ProgressBar::update(const Progress& progress) {
  const auto now = Clock::now();
  if (progress.stage != stage_) {
    if (drawn_) std::fputc('\n', stderr);
    drawn_ = false;
    stage_ = progress.stage;
    stage_start_ = now;
  }
  const bool last = progress.total > 0 && progress.done >= progress.total;
  if (!enabled_ || (drawn_ && !last && now - last_draw_ < std::chrono::milliseconds(100))) {
    return true;
  }
  last_draw_ = now;
  drawn_ = true;
  const double elapsed = std::chrono::duration<double>(now - stage_start_).count();
  const double fraction =
      progress.total > 0 ? static_cast<double>(progress.done) / static_cast<double>(progress.total)
                         : 0.0;
  constexpr int kWidth = 30;
  const int filled = static_cast<int>(fraction * kWidth);
  const std::string eta =
      fraction > 0 ? formatDuration(elapsed * (1 - fraction) / fraction) : std::string("?");
  std::fprintf(stderr, "\r%-28s [%s%s] %3d%% %zu/%zu  %s elapsed, ETA %s   ", stage_.c_str(),
               std::string(static_cast<std::size_t>(filled), '#').c_str(),
               std::string(static_cast<std::size_t>(kWidth - filled), '.').c_str(),
               static_cast<int>(fraction * 100), progress.done, progress.total,
               formatDuration(elapsed).c_str(), eta.c_str());
  std::fflush(stderr);
  return true;
}

ProgressCallback ProgressBar::callback() {
  return [this](const Progress& p) { return update(p); };
}

void ProgressBar::finish() {
  if (drawn_) std::fputc('\n', stderr);
  drawn_ = false;
}

}  // namespace hmr

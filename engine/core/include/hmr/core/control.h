#pragma once
// How a long operation is run: on which pool, with what feedback, until when. Fits, frames,
// batch runs, dataset generation and training take a Control; the CLI passes a progress bar,
// the studio a progress widget and a Cancel button's token.
//
// Cancelling is not an error: an operation that sees the token (or a progress callback that
// returns false) stops at its next check and reports Termination::kCancelled in its summary.
#include <atomic>
#include <optional>
#include <string_view>
#include <utility>

#include "hmr/core/executor.h"
#include "hmr/core/progress.h"

namespace hmr {

// Shared between the thread that cancels and the worker that checks; thread-safe.
class CancelToken {
 public:
  void cancel() noexcept { flag_.store(true, std::memory_order_relaxed); }
  void reset() noexcept { flag_.store(false, std::memory_order_relaxed); }
  bool cancelled() const noexcept { return flag_.load(std::memory_order_relaxed); }

 private:
  std::atomic<bool> flag_{false};
};

struct Control {
  Control() = default;
  explicit Control(Executor* pool, const CancelToken* token = nullptr, ProgressCallback report = {})
      : executor(pool), cancel(token), progress(std::move(report)) {}

  Executor* executor = nullptr;         // null: Executor::shared()
  const CancelToken* cancel = nullptr;  // may be null
  ProgressCallback progress;            // may be empty; returning false cancels

  Executor& pool() const { return executorOr(executor); }
  bool cancelled() const { return cancel != nullptr && cancel->cancelled(); }
  // Reports progress; true when the operation should stop (token set or callback said so).
  bool report(const Progress& p) const;
  // The same Control without progress reports (for the inner steps of a reported job).
  Control quiet() const { return Control(executor, cancel); }
};

// How a solver, a frame or a batch ended (as Ceres' TerminationType).
enum class Termination { kConverged, kNoConvergence, kFailure, kCancelled };
// "converged", "no_convergence", "failure", "cancelled".
const char* terminationName(Termination t);
std::optional<Termination> terminationFromName(std::string_view name);

}  // namespace hmr

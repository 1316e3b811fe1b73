#pragma once
// The one thread pool of the engine. Every parallel loop runs through an Executor; the studio,
// the CLI and the training loop share one (Executor::shared(), or one they create with a
// thread count) instead of each call spawning threads of its own.
//
// parallelFor(n, body) runs body(0..n-1) on the pool's workers and the calling thread and
// returns when all have run. The first exception a body throws is rethrown in the caller once
// the items already started have finished; items not yet started are skipped. Nested loops are
// safe: a caller always works on its own items, so it never waits for a queued task.
// Results must not depend on which thread ran an item (use per-item seeds): then any thread
// count gives the same output.
#include <cstddef>
#include <functional>
#include <memory>

namespace hmr {

class Executor {
 public:
  // `threads` in [1, 256]: the parallelism of a loop, the calling thread included (1: loops run
  // on the caller alone). Throws InputError outside that range.
  explicit Executor(int threads);
  ~Executor();
  Executor(const Executor&) = delete;
  Executor& operator=(const Executor&) = delete;

  int threads() const { return threads_; }
  void parallelFor(std::size_t n, const std::function<void(std::size_t)>& body);

  // A process-wide pool with one thread per hardware thread.
  static Executor& shared();

 private:
  struct Impl;
  int threads_;
  std::unique_ptr<Impl> impl_;
};

// `executor` or, when null, Executor::shared().
inline Executor& executorOr(Executor* executor) {
  return executor != nullptr ? *executor : Executor::shared();
}

}  // namespace hmr

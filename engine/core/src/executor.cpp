#include "hmr/core/executor.h"

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <deque>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

#include "hmr/core/error.h"

namespace hmr {
namespace {

// One parallelFor call. Helper tasks may start after the call returned (the loop was finished
// by others); they then claim an index >= n and leave without touching `body`.
struct Loop {
  std::size_t n = 0;
  const std::function<void(std::size_t)>* body = nullptr;
  std::atomic<std::size_t> next{0};
  std::atomic<bool> failed{false};
  std::mutex m;
  std::condition_variable cv;
  std::size_t completed = 0;  // indices < n run or skipped
  std::exception_ptr error;

  void work() {
    for (;;) {
      const std::size_t i = next.fetch_add(1);
      if (i >= n) return;
      std::exception_ptr e;
      if (!failed.load()) {
        try {
          (*body)(i);
        } catch (...) {
          e = std::current_exception();
        }
      }
      std::lock_guard lock(m);
      if (e && !error) {
        error = e;
        failed = true;
      }
      if (++completed == n) cv.notify_all();
    }
  }
};

}  // namespace

struct Executor::Impl {
  std::mutex m;
  std::condition_variable cv;
  std::deque<std::function<void()>> queue;
  bool stop = false;
  std::vector<std::thread> workers;

  void run() {
    for (;;) {
      std::function<void()> task;
      {
        std::unique_lock lock(m);
        cv.wait(lock, [&] { return stop || !queue.empty(); });
        if (queue.empty()) return;
        task = std::move(queue.front());
        queue.pop_front();
      }
      task();
    }
  }
};

Executor::Executor(int threads) : threads_(threads), impl_(std::make_unique<Impl>()) {
  if (threads < 1 || threads > 256) throw InputError("threads must lie in [1, 256]");
  for (int t = 1; t < threads; ++t) impl_->workers.emplace_back([this] { impl_->run(); });
}

Executor::~Executor() {
  {
    std::lock_guard lock(impl_->m);
    impl_->stop = true;
  }
  impl_->cv.notify_all();
  for (auto& w : impl_->workers) w.join();
}

void Executor::parallelFor(std::size_t n, const std::function<void(std::size_t)>& body) {
  if (n == 0) return;
  if (threads_ == 1 || n == 1) {
    for (std::size_t i = 0; i < n; ++i) body(i);
    return;
  }
  auto loop = std::make_shared<Loop>();
  loop->n = n;
  loop->body = &body;
  const std::size_t helpers = std::min<std::size_t>(impl_->workers.size(), n - 1);
  {
    std::lock_guard lock(impl_->m);
    for (std::size_t h = 0; h < helpers; ++h) impl_->queue.emplace_back([loop] { loop->work(); });
  }
  impl_->cv.notify_all();
  loop->work();
  std::unique_lock lock(loop->m);
  loop->cv.wait(lock, [&] { return loop->completed == n; });
  if (loop->error) std::rethrow_exception(loop->error);
}

Executor& Executor::shared() {
  static Executor pool(static_cast<int>(std::clamp(std::thread::hardware_concurrency(), 1u, 256u)));
  return pool;
}

}  // namespace hmr

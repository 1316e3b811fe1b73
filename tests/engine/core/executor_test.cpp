// The shared thread pool: every item runs once, a worker's exception reaches the caller (the
// process does not abort), nested loops do not deadlock; cancel tokens and terminations.
#include "hmr/core/executor.h"

#include <gtest/gtest.h>

#include <atomic>
#include <mutex>
#include <set>
#include <stdexcept>
#include <thread>
#include <vector>

#include "hmr/core/control.h"
#include "hmr/core/error.h"
#include "test_util.h"

namespace hmr {
namespace {

TEST(Executor, RunsEveryItemOnceOnSeveralThreads) {
  for (const int threads : {1, 2, 4}) {
    Executor pool(threads);
    std::vector<std::atomic<int>> hits(1000);
    std::mutex m;
    std::set<std::thread::id> ids;
    pool.parallelFor(hits.size(), [&](std::size_t i) {
      ++hits[i];
      const std::lock_guard lock(m);
      ids.insert(std::this_thread::get_id());
      std::this_thread::yield();
    });
    for (const auto& h : hits) ASSERT_EQ(h.load(), 1);
    EXPECT_LE(static_cast<int>(ids.size()), threads);
  }
  Executor one(1);
  std::vector<std::size_t> order;
  one.parallelFor(5, [&](std::size_t i) { order.push_back(i); });
  EXPECT_EQ(order, (std::vector<std::size_t>{0, 1, 2, 3, 4}));  // the caller, in order
}

TEST(Executor, AWorkersExceptionReachesTheCaller) {
  Executor pool(3);
  std::atomic<int> ran{0};
  HMR_EXPECT_THROW_WITH(pool.parallelFor(200,
                                         [&](std::size_t i) {
                                           ++ran;
                                           if (i == 17) throw InputError("item 17 is bad");
                                         }),
                        InputError, "item 17 is bad");
  EXPECT_GE(ran.load(), 18);
  // Not only hmr errors: anything thrown comes back, and the pool still works after.
  EXPECT_THROW(pool.parallelFor(10, [](std::size_t) { throw std::logic_error("x"); }),
               std::logic_error);
  std::atomic<int> after{0};
  pool.parallelFor(50, [&](std::size_t) { ++after; });
  EXPECT_EQ(after.load(), 50);
}

TEST(Executor, NestedLoopsFinish) {
  Executor pool(2);
  std::atomic<int> inner{0};
  pool.parallelFor(8, [&](std::size_t) { pool.parallelFor(16, [&](std::size_t) { ++inner; }); });
  EXPECT_EQ(inner.load(), 8 * 16);
}

TEST(Executor, RefusesBadThreadCounts) {
  HMR_EXPECT_THROW_WITH(Executor(0), InputError, "threads must lie in [1, 256]");
  HMR_EXPECT_THROW_WITH(Executor(257), InputError, "threads must lie in [1, 256]");
  EXPECT_GE(Executor::shared().threads(), 1);
}

TEST(Control, ReportsCancelFromTokenAndCallback) {
  CancelToken token;
  int calls = 0;
  Control c{nullptr, &token, [&](const Progress& p) {
              ++calls;
              return p.done < 3;
            }};
  EXPECT_FALSE(c.report({1, 10, "x"}));
  EXPECT_TRUE(c.report({3, 10, "x"}));  // the callback asks to stop
  EXPECT_EQ(calls, 2);
  token.cancel();
  EXPECT_TRUE(c.cancelled());
  EXPECT_TRUE(c.report({0, 10, "x"}));
  EXPECT_EQ(calls, 2);  // a cancelled job is not reported any more
  EXPECT_FALSE(c.quiet().progress);
  EXPECT_TRUE(c.quiet().cancelled());
  EXPECT_EQ(&c.pool(), &Executor::shared());
}

TEST(Control, TerminationNamesRoundTrip) {
  for (const Termination t : {Termination::kConverged, Termination::kNoConvergence,
                              Termination::kFailure, Termination::kCancelled})
    EXPECT_EQ(terminationFromName(terminationName(t)), t);
  EXPECT_STREQ(terminationName(Termination::kCancelled), "cancelled");
  EXPECT_FALSE(terminationFromName("done").has_value());
}

}  // namespace
}  // namespace hmr

#include "hmr/core/progress.h"

#include <gtest/gtest.h>

namespace hmr {
namespace {

TEST(Progress, FormatsDurations) {
  EXPECT_EQ(formatDuration(3.25), "3.2s");
  EXPECT_EQ(formatDuration(185), "3m05s");
  EXPECT_EQ(formatDuration(3720), "1h02m");
  EXPECT_EQ(formatDuration(-1), "0.0s");
}

TEST(Progress, BarCallbackKeepsGoing) {
  ProgressBar bar(false);
  auto cb = bar.callback();
  EXPECT_TRUE(cb(Progress{1, 10, "stage"}));
  EXPECT_TRUE(cb(Progress{10, 10, "stage"}));
}

}  // namespace
}  // namespace hmr

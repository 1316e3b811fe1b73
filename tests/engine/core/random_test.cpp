#include "hmr/core/random.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>
#include <vector>

namespace hmr {
namespace {

std::vector<int> shuffled(int n, std::uint64_t seed) {
  std::vector<int> v(static_cast<std::size_t>(n));
  std::iota(v.begin(), v.end(), 0);
  std::mt19937_64 rng(seed);
  deterministicShuffle(v.begin(), v.end(), rng);
  return v;
}

TEST(Random, DeterministicShuffleIsAPermutationFixedByTheSeed) {
  const std::vector<int> a = shuffled(100, 7);
  EXPECT_EQ(a, shuffled(100, 7));
  EXPECT_NE(a, shuffled(100, 8));
  std::vector<int> sorted = a;
  std::sort(sorted.begin(), sorted.end());
  std::vector<int> identity(100);
  std::iota(identity.begin(), identity.end(), 0);
  EXPECT_EQ(sorted, identity);
  EXPECT_NE(a, identity);
  EXPECT_TRUE(shuffled(0, 1).empty());
  EXPECT_EQ(shuffled(1, 1), std::vector<int>{0});
}

TEST(Random, DeterministicShuffleGivesTheSameOrderOnEveryStandardLibrary) {
  // Fixed by mt19937_64 (specified by the standard) and the Fisher-Yates steps alone.
  EXPECT_EQ(shuffled(10, 1), (std::vector<int>{1, 7, 3, 9, 4, 0, 5, 2, 6, 8}));
}

}  // namespace
}  // namespace hmr

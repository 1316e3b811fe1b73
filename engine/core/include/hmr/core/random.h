#pragma once
// Deterministic random numbers. std::uniform_real_distribution and friends differ between
// standard libraries, so the project draws its own from std::mt19937_64 bits: the same seed
// gives the same data on every platform.
#include <algorithm>
#include <cstdint>
#include <iterator>
#include <random>

namespace hmr {

// A uniform double in [0, 1) from the top 53 bits of `bits`.
inline double unitFromBits(std::uint64_t bits) {
  return static_cast<double>(bits >> 11) * 0x1.0p-53;
}
// Uniform in [lo, hi).
double uniformIn(std::mt19937_64& rng, double lo, double hi);
// Gaussian with mean 0 and standard deviation `sigma` (Box-Muller).
double gaussian(std::mt19937_64& rng, double sigma);
// A 64-bit mix of two values (SplitMix64 finaliser), for per-item seeds and hashes.
std::uint64_t mixSeed(std::uint64_t a, std::uint64_t b);

// Shuffles [first, last) in place (Fisher-Yates: position i swaps with rng() % (i + 1), from
// the back). Unlike std::shuffle, the same seed gives the same order on every standard library.
template <class RandomIt>
void deterministicShuffle(RandomIt first, RandomIt last, std::mt19937_64& rng) {
  using Diff = typename std::iterator_traits<RandomIt>::difference_type;
  for (Diff i = (last - first) - 1; i > 0; --i) {
    const auto j = static_cast<Diff>(rng() % static_cast<std::uint64_t>(i + 1));
    std::iter_swap(first + i, first + j);
  }
}

}  // namespace hmr

#pragma once
// Deterministic random numbers. std::uniform_real_distribution and friends differ between
// standard libraries, so the project draws its own from std::mt19937_64 bits: the same seed
// gives the same data on every platform.
#include <cstdint>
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

}  // namespace hmr

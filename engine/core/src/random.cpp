#include "hmr/core/random.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace hmr {

double uniformIn(std::mt19937_64& rng, double lo, double hi) {
  return lo + (hi - lo) * unitFromBits(rng());
}

double gaussian(std::mt19937_64& rng, double sigma) {
  const double u1 = std::max(unitFromBits(rng()), 1e-300), u2 = unitFromBits(rng());
  return sigma * std::sqrt(-2 * std::log(u1)) * std::cos(2 * std::numbers::pi * u2);
}

std::uint64_t mixSeed(std::uint64_t a, std::uint64_t b) {
  std::uint64_t z = a + 0x9e3779b97f4a7c15ULL * (b + 1);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

}  // namespace hmr

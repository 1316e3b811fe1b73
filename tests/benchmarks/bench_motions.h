#pragma once
// The motion clips benchmarks pose people with: the shared clips (HMR_TEST_ASSETS/motions), or
// none when a clone has no ../shared beside it; people then take procedural poses only (the
// timings are of other poses than the recorded figures), and the benchmark says so.
#include <cstdio>
#include <filesystem>

#include "hmr/sim/pose_sampler.h"

namespace hmr::bench {

inline MotionLibrary sharedMotionsOrNone(const BodyModel& model) {
  const std::filesystem::path dir = std::filesystem::path(HMR_TEST_ASSETS) / "motions";
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec)) {
    std::fprintf(stderr, "benchmark: no motion clips at %s: procedural poses only\n", dir.c_str());
    return {};
  }
  return MotionLibrary::load(dir, model);
}

}  // namespace hmr::bench

// Loads one frame through the reader registry and prints its point count and the process's
// peak resident memory: "points N dropped D peak_rss_mb M", or "error: ..." (exit 1).
#include <sys/resource.h>

#include <cstdio>

#include "hmr/plugins/builtin_readers.h"

int main(int argc, char** argv) {
  if (argc != 2) return 2;
  auto peak = [] {
    rusage u{};
    getrusage(RUSAGE_SELF, &u);
    return static_cast<double>(u.ru_maxrss) / 1024.0;  // kB -> MB
  };
  try {
    const hmr::Frame f = hmr::builtinReaders().read(argv[1]);
    std::printf("points %zu dropped %zu peak_rss_mb %.0f\n", f.cloud.size(), f.dropped_non_finite,
                peak());
    return 0;
  } catch (const std::exception& e) {
    std::printf("error: %s\npeak_rss_mb %.0f\n", e.what(), peak());
    return 1;
  }
}

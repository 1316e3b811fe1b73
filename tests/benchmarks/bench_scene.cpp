// Scene benchmarks. Target: localising the people in a 64-beam frame (HDL-64E, ground
// removal + clustering + filtering) in at most 100 ms.
#include <benchmark/benchmark.h>

#include <filesystem>

#include "hmr/body/model_npz.h"
#include "hmr/io/point_cloud.h"
#include "hmr/scene/localize.h"
#include "hmr/sim/synth.h"

namespace {

// A generated HDL-64E frame with 8 persons (written once to a temporary folder).
const hmr::PointCloud& frame() {
  static const hmr::PointCloud cloud = [] {
    const auto dir = std::filesystem::temp_directory_path() / "hmr_bench_scene";
    const hmr::BodyModel model = hmr::loadBodyModel(HMR_TEST_MODEL);
    const hmr::MotionLibrary lib =
        hmr::MotionLibrary::load(std::string(HMR_TEST_ASSETS) + "/motions", model);
    hmr::SceneSynthOptions options;
    options.persons = 8;
    options.seed = 3;
    hmr::writeScene(dir, model, &lib, hmr::builtinSensor("hdl64e"), options);
    hmr::PointCloud c = hmr::readPcd(dir / "frame_000000.pcd");
    std::filesystem::remove_all(dir);
    return c;
  }();
  return cloud;
}

void BM_GroundRemoval(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(hmr::removeGround(frame()).stats.ground_points);
  state.counters["points"] = static_cast<double>(frame().size());
}
BENCHMARK(BM_GroundRemoval)->Unit(benchmark::kMillisecond);

void BM_LocalizeFrame(benchmark::State& state) {
  hmr::LocalizeStats stats;
  for (auto _ : state) {
    const hmr::Localization loc = hmr::localizePersons(frame());
    stats = loc.stats;
    benchmark::DoNotOptimize(loc.persons.size());
  }
  state.counters["points"] = static_cast<double>(frame().size());
  state.counters["ground_ms"] = stats.ground_ms;
  state.counters["cluster_ms"] = stats.cluster_ms;
  state.counters["clusters"] = stats.clusters;
}
BENCHMARK(BM_LocalizeFrame)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();

// Scene benchmarks. Targets: localising the people in a 64-beam frame (HDL-64E, ground
// removal + clustering + filtering) in at most 100 ms; localisation plus verification of the
// candidates (hmr/scene/verify.h) of a 64-beam street frame in at most 150 ms.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <filesystem>

#include "bench_motions.h"
#include "hmr/body/model_npz.h"
#include "hmr/io/point_cloud.h"
#include "hmr/scene/localize.h"
#include "hmr/scene/pipeline.h"
#include "hmr/scene/verify.h"
#include "hmr/sim/synth.h"

namespace {

// A generated HDL-64E frame with 8 persons (written once to a temporary folder).
hmr::PointCloud makeFrame(hmr::SceneClutter clutter) {
  const auto dir = std::filesystem::temp_directory_path() / "hmr_bench_scene";
  const hmr::BodyModel model = hmr::loadBodyModel(HMR_TEST_MODEL);
  const hmr::MotionLibrary lib = hmr::bench::sharedMotionsOrNone(model);
  hmr::SceneSynthOptions options;
  options.persons = 8;
  options.seed = 3;
  options.clutter = clutter;
  hmr::writeScene(dir, model, &lib, hmr::builtinSensor("hdl64e"), options);
  hmr::PointCloud c = hmr::readPcd(dir / "frame_000000.pcd");
  std::filesystem::remove_all(dir);
  return c;
}
// The boxes scene the 100 ms target was measured on, and a street.
const hmr::PointCloud& frame() {
  static const hmr::PointCloud cloud = makeFrame(hmr::SceneClutter::kBoxes);
  return cloud;
}
const hmr::PointCloud& streetFrame() {
  static const hmr::PointCloud cloud = makeFrame(hmr::SceneClutter::kStreet);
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

void BM_LocalizeAndVerifyStreetFrame(benchmark::State& state) {
  const hmr::PersonVerifier verifier =
      hmr::PersonVerifier::load(std::string(HMR_TEST_RESOURCES) + "/person_verifier.json");
  std::size_t candidates = 0, kept = 0;
  for (auto _ : state) {
    hmr::Localization loc = hmr::localizePersons(streetFrame());
    hmr::scoreCandidates(streetFrame(), verifier, loc);
    candidates = loc.persons.size();
    kept = static_cast<std::size_t>(
        std::count_if(loc.persons.begin(), loc.persons.end(), [](const hmr::PersonCandidate& c) {
          return c.verifier_score >= hmr::kDefaultMinPersonScore;
        }));
    benchmark::DoNotOptimize(kept);
  }
  state.counters["points"] = static_cast<double>(streetFrame().size());
  state.counters["candidates"] = static_cast<double>(candidates);
  state.counters["verified"] = static_cast<double>(kept);
}
BENCHMARK(BM_LocalizeAndVerifyStreetFrame)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();

// Simulation benchmarks. Targets: at least 200 person samples per second on the 2 cores, and a
// full 64-beam frame with 5 persons in under 100 ms.
#include <benchmark/benchmark.h>

#include <atomic>
#include <thread>

#include "bench_motions.h"
#include "hmr/body/model_npz.h"
#include "hmr/sim/lidar.h"
#include "hmr/sim/synth.h"
#include "hmr/sim/world.h"

namespace {

const hmr::BodyModel& model() {
  static const hmr::BodyModel m = hmr::loadBodyModel(HMR_TEST_MODEL);
  return m;
}
const hmr::MotionLibrary& motions() {
  static const hmr::MotionLibrary lib = hmr::bench::sharedMotionsOrNone(model());
  return lib;
}

// Person crops on `threads` workers; reports samples per second.
void BM_PersonSamples(benchmark::State& state) {
  const hmr::PoseSampler sampler(&motions(), 10);
  const hmr::SensorModel sensor = hmr::builtinSensor("hdl64e");
  const hmr::PersonSynthOptions options;
  hmr::Executor pool(static_cast<int>(state.range(0)));
  constexpr int kBatch = 64;
  std::uint64_t seed = 0;
  for (auto _ : state) {
    pool.parallelFor(kBatch, [&](std::size_t i) {
      benchmark::DoNotOptimize(
          hmr::synthesizePerson(model(), sampler, sensor, options, seed + i).points.size());
    });
    seed += kBatch;
  }
  state.SetItemsProcessed(state.iterations() * kBatch);
}
BENCHMARK(BM_PersonSamples)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

// One frame of a scene with 5 walking persons: pose, refit, full HDL-64E revolution.
void BM_SceneFrame(benchmark::State& state) {
  const hmr::SensorModel sensor = hmr::builtinSensor("hdl64e");
  std::mt19937_64 rng(1);
  const hmr::Ground ground(rng, 0.03, 0.06, 0.02);
  hmr::RayScene scene;
  const hmr::TriangleSoup g = ground.mesh(Eigen::Vector2d::Zero(), 70, 2, 1);
  scene.add(g.vertices, g.faces);
  for (int i = 0; i < 10; ++i) {
    const hmr::TriangleSoup car =
        hmr::boxMesh(Eigen::Vector3d(8 + 3 * i, (i % 2 ? 6 : -6), 0), {4.5, 1.8, 1.5}, 0.2 * i);
    scene.add(car.vertices, car.faces);
  }
  const auto& clip = motions().clips().front();
  std::vector<int> ids;
  for (int k = 0; k < 5; ++k) {
    const hmr::BodyParams p =
        hmr::placeBody(model(), clip.frames[0], k, Eigen::Vector2d(6 + 4 * k, 2 - k), ground);
    ids.push_back(scene.add(model().forward(p).vertices, model().data().faces, true));
  }
  scene.commit();
  hmr::ScanOptions o;
  hmr::Executor scan_pool(static_cast<int>(state.range(0)));
  o.executor = &scan_pool;
  std::size_t frame = 0, points = 0;
  for (auto _ : state) {
    for (int k = 0; k < 5; ++k) {
      const hmr::BodyParams p = hmr::placeBody(
          model(), clip.frames[(frame * 12 + static_cast<std::size_t>(k)) % clip.frames.size()], k,
          Eigen::Vector2d(6 + 4 * k + 0.1 * static_cast<double>(frame), 2 - k), ground);
      scene.update(ids[static_cast<std::size_t>(k)], model().forward(p).vertices);
    }
    scene.commit();
    points = hmr::scanScene(scene, sensor, sensor.worldFromSensor(), frame++, o).size();
  }
  state.counters["points"] = static_cast<double>(points);
}
BENCHMARK(BM_SceneFrame)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();

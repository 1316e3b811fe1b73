// Solver benchmarks. Target: MeshIK at most 1 ms per person.
#include <benchmark/benchmark.h>

#include <random>

#include "bench_motions.h"
#include "hmr/body/model_npz.h"
#include "hmr/core/random.h"
#include "hmr/sim/synth.h"
#include "hmr/solve/fit.h"
#include "hmr/solve/mesh_ik.h"

namespace {

const hmr::BodyModel& model() {
  static const hmr::BodyModel m = hmr::loadBodyModel(HMR_TEST_MODEL);
  return m;
}

std::vector<hmr::Points3> meshes(int n) {
  std::mt19937_64 rng(2);
  std::vector<hmr::Points3> out;
  for (int i = 0; i < n; ++i) {
    hmr::BodyParams p;
    for (int k = 0; k < p.pose.size(); ++k) p.pose.data()[k] = hmr::gaussian(rng, 0.3);
    for (int b = 0; b < 10; ++b) p.betas[b] = hmr::gaussian(rng, 1.0);
    out.push_back(model().forward(p).vertices);
  }
  return out;
}

void BM_MeshIkOnePerson(benchmark::State& state) {
  const auto m = meshes(16);
  const hmr::MeshIk ik(model());
  std::size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(ik.solve(m[i++ % m.size()]).rms_error_m);
}
BENCHMARK(BM_MeshIkOnePerson)->Unit(benchmark::kMillisecond);

void BM_MeshIkBatch(benchmark::State& state) {
  const auto m = meshes(64);
  hmr::Executor pool(static_cast<int>(state.range(0)));
  const hmr::MeshIk ik(model());
  for (auto _ : state) benchmark::DoNotOptimize(ik.solve(m, &pool).data());
  state.SetItemsProcessed(state.iterations() * 64);
}
BENCHMARK(BM_MeshIkBatch)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

// Smplify-Cloud on HDL-64E person crops (5-25 m) with all 24 keypoints (+-2 cm). Targets:
// cold start <= 2 s, refit from a nearby start <= 200 ms.
struct FitCase {
  hmr::PersonSample sample;
  hmr::KeypointSet keypoints;
  hmr::BodyParams near;
};
const std::vector<FitCase>& fitCases() {
  static const std::vector<FitCase> cases = [] {
    const hmr::MotionLibrary lib = hmr::bench::sharedMotionsOrNone(model());
    const hmr::PoseSampler sampler(&lib, 10);
    std::mt19937_64 rng(3);
    std::vector<FitCase> out;
    for (int i = 0; i < 8; ++i) {
      FitCase c;
      c.sample =
          hmr::synthesizePerson(model(), sampler, hmr::builtinSensor("hdl64e"),
                                hmr::PersonSynthOptions{}, 500 + static_cast<std::uint64_t>(i));
      for (int k = 0; k < 24; ++k) {
        for (int d = 0; d < 3; ++d)
          c.keypoints.positions(k, d) = c.sample.joints(k, d) + hmr::gaussian(rng, 0.02);
        c.keypoints.weight[static_cast<std::size_t>(k)] = 1;
      }
      c.near = c.sample.params;
      for (int q = 0; q < 72; ++q) c.near.pose.data()[q] += hmr::gaussian(rng, 0.05);
      out.push_back(c);
    }
    return out;
  }();
  return cases;
}
const hmr::PosePrior& prior() {
  static const hmr::PosePrior p = hmr::PosePrior::load(HMR_SOURCE_RESOURCES "/pose_prior.npz");
  return p;
}

void BM_FitColdStart(benchmark::State& state) {
  std::size_t i = 0;
  for (auto _ : state) {
    const FitCase& c = fitCases()[i++ % fitCases().size()];
    benchmark::DoNotOptimize(
        hmr::fitBody(model(), &prior(), c.keypoints, c.sample.points).summary.final_cost);
  }
}
BENCHMARK(BM_FitColdStart)->Unit(benchmark::kMillisecond);

void BM_FitRefit(benchmark::State& state) {
  std::size_t i = 0;
  for (auto _ : state) {
    const FitCase& c = fitCases()[i++ % fitCases().size()];
    benchmark::DoNotOptimize(
        hmr::fitBody(model(), &prior(), c.keypoints, c.sample.points, {}, &c.near)
            .summary.final_cost);
  }
}
BENCHMARK(BM_FitRefit)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();

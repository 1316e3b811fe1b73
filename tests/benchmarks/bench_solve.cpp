// Solver benchmarks. Target: MeshIK at most 1 ms per person.
#include <benchmark/benchmark.h>

#include <random>

#include "hmr/body/model_npz.h"
#include "hmr/core/random.h"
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
  hmr::MeshIkOptions o;
  o.threads = static_cast<int>(state.range(0));
  const hmr::MeshIk ik(model(), o);
  for (auto _ : state) benchmark::DoNotOptimize(ik.solve(m).data());
  state.SetItemsProcessed(state.iterations() * 64);
}
BENCHMARK(BM_MeshIkBatch)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();

// Body-model benchmarks: LBS per body (target: under 1 ms for one body on one core), the
// joints-only forward, the vertex hierarchy and the OpenBody build.
#include <benchmark/benchmark.h>

#include <filesystem>
#include <random>

#include "hmr/body/model_npz.h"
#include "hmr/body/openbody.h"

namespace {

const hmr::BodyModel& model() {
  static const hmr::BodyModel m = hmr::loadBodyModel(HMR_TEST_MODEL);
  return m;
}

std::vector<hmr::BodyParams> randomParams(int n) {
  std::mt19937 rng(7);
  std::normal_distribution<double> pose(0.0, 0.3), shape(0.0, 1.0);
  std::vector<hmr::BodyParams> out(static_cast<std::size_t>(n));
  for (auto& p : out) {
    for (int i = 0; i < p.pose.size(); ++i) p.pose.data()[i] = pose(rng);
    for (int i = 0; i < 10; ++i) p.betas[i] = shape(rng);
  }
  return out;
}

void BM_LbsOneBody(benchmark::State& state) {
  const auto params = randomParams(64);
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(model().forward(params[i++ % params.size()]).vertices.data());
  }
  state.SetLabel(std::to_string(model().numVertices()) + " vertices");
}
BENCHMARK(BM_LbsOneBody)->Unit(benchmark::kMicrosecond);

void BM_LbsBatch(benchmark::State& state) {
  const auto params = randomParams(static_cast<int>(state.range(0)));
  for (auto _ : state) benchmark::DoNotOptimize(model().forward(params).data());
  state.SetItemsProcessed(state.iterations() * state.range(0));
}
BENCHMARK(BM_LbsBatch)->Arg(32)->Unit(benchmark::kMillisecond);

void BM_JointsOnly(benchmark::State& state) {
  const auto params = randomParams(64);
  hmr::ForwardOptions o;
  o.vertices = false;
  std::size_t i = 0;
  for (auto _ : state)
    benchmark::DoNotOptimize(model().forward(params[i++ % params.size()], o).joints.data());
}
BENCHMARK(BM_JointsOnly)->Unit(benchmark::kMicrosecond);

void BM_BuildHierarchy(benchmark::State& state) {
  for (auto _ : state) {
    benchmark::DoNotOptimize(
        hmr::MeshHierarchy::build(model().numVertices(), model().data().faces).numLevels());
  }
}
BENCHMARK(BM_BuildHierarchy)->Unit(benchmark::kMillisecond);

void BM_BuildOpenBody(benchmark::State& state) {
  hmr::OpenBodyOptions o;
  o.assets_dir = HMR_TEST_ASSETS;
  std::error_code ec;
  if (!std::filesystem::is_regular_file(o.assets_dir / "3dobjs" / "base.obj", ec)) {
    state.SkipWithError("needs the MakeHuman assets (../shared/makehuman beside the checkout)");
    return;
  }
  for (auto _ : state) benchmark::DoNotOptimize(hmr::buildOpenBody(o).v_template.data());
}
BENCHMARK(BM_BuildOpenBody)->Unit(benchmark::kSecond)->Iterations(1);

}  // namespace

BENCHMARK_MAIN();

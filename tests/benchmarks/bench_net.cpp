// The learned engine's speed. Targets (issue 13): one person at batch 1 in at most 50 ms on the
// 2 cores (PRN / MRN / MeshIK as counters), and `hmr run` on a 64-beam frame with 8 people at
// 20 persons per second or more, end to end (localisation + network per person).
// The weights are resources/lidar_hmr.pt when shipped, else fresh ones of the shipped
// network's config (resources/train.json): the speed does not depend on the values.
// Run with OPENBLAS_CORETYPE and OPENBLAS_L2_SIZE unset (they halve OpenBLAS' speed here):
//   env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE ./build/bin/bench_net
#include <benchmark/benchmark.h>

#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>

#include "bench_motions.h"
#include "hmr/body/model_npz.h"
#include "hmr/io/json_file.h"
#include "hmr/io/point_cloud.h"
#include "hmr/net/lidar_hmr.h"
#include "hmr/scene/pipeline.h"
#include "hmr/sim/synth.h"
#include "network_body.h"

namespace {

std::shared_ptr<const hmr::BodyModel> model() {
  static const auto m = std::make_shared<const hmr::BodyModel>(hmr::loadBodyModel(HMR_TEST_MODEL));
  return m;
}

const hmr::MotionLibrary& motions() {
  static const hmr::MotionLibrary lib = hmr::bench::sharedMotionsOrNone(*model());
  return lib;
}

const hmr::LidarHmrNet& net() {
  static const hmr::LidarHmrNet n = [] {
    const std::filesystem::path shipped = HMR_SOURCE_RESOURCES "/lidar_hmr.pt";
    if (std::filesystem::exists(shipped)) return hmr::LidarHmrNet::load(shipped, model());
    const hmr::TrainConfig cfg = hmr::trainConfigFromJson(
        hmr::readJsonFile(HMR_SOURCE_RESOURCES "/train.json"), "resources/train.json");
    return hmr::LidarHmrNet(model(), cfg.net, 1);
  }();
  return n;
}

const char* weightsLabel() {
  return std::filesystem::exists(HMR_SOURCE_RESOURCES "/lidar_hmr.pt") ? "shipped weights"
                                                                       : "fresh weights";
}

// An HDL-64E person crop at 8-20 m.
hmr::PointCloud personCrop(std::uint64_t seed) {
  const hmr::PoseSampler sampler(&motions(), model()->numBetas());
  hmr::PersonSynthOptions o;
  o.min_distance_m = 8;
  o.max_distance_m = 20;
  const hmr::PersonSample p =
      hmr::synthesizePerson(*model(), sampler, hmr::builtinSensor("hdl64e"), o, seed);
  hmr::PointCloud c;
  c.points = p.points;
  return c;
}

void BM_NetOnePerson(benchmark::State& state) {
  hmr::LidarHmrNet::setThreads(static_cast<int>(state.range(0)));
  const hmr::PointCloud crop = personCrop(11);
  hmr::NetTimings sum;
  int n = 0;
  for (auto _ : state) {
    const hmr::NetResult r = net().infer(crop);
    sum.prn_ms += r.timings.prn_ms;
    sum.mrn_ms += r.timings.mrn_ms;
    sum.mesh_ik_ms += r.timings.mesh_ik_ms;
    ++n;
  }
  state.counters["points"] = static_cast<double>(crop.size());
  state.counters["prn_ms"] = sum.prn_ms / n;
  state.counters["mrn_ms"] = sum.mrn_ms / n;
  state.counters["mesh_ik_ms"] = sum.mesh_ik_ms / n;
  state.SetLabel(weightsLabel());
}
BENCHMARK(BM_NetOnePerson)->Arg(2)->Arg(1)->ArgName("torch_threads")->Unit(benchmark::kMillisecond);

// One batch of 8 crops (the batched path: one forward pass).
void BM_NetBatchOfEight(benchmark::State& state) {
  hmr::LidarHmrNet::setThreads(2);
  std::vector<hmr::PointCloud> crops;
  for (std::uint64_t s = 0; s < 8; ++s) crops.push_back(personCrop(20 + s));
  for (auto _ : state) benchmark::DoNotOptimize(net().infer(crops).size());
  state.counters["persons_per_s"] = benchmark::Counter(
      8.0 * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.SetLabel(weightsLabel());
}
BENCHMARK(BM_NetBatchOfEight)->Unit(benchmark::kMillisecond);

// processFrame on a generated HDL-64E frame with 8 persons, as `hmr run --engine lidar-hmr`
// runs it: persons in parallel on 2 workers, one libtorch thread each.
void BM_RunFrameLidarHmr(benchmark::State& state) {
  static const hmr::Frame frame = [] {
    const auto dir = std::filesystem::temp_directory_path() / "hmr_bench_net_scene";
    hmr::SceneSynthOptions options;
    options.persons = 8;
    options.seed = 3;
    options.clutter = hmr::SceneClutter::kBoxes;  // the frame of the recorded figures
    hmr::writeScene(dir, *model(), &motions(), hmr::builtinSensor("hdl64e"), options);
    hmr::Frame f;
    f.cloud = hmr::readPcd(dir / "frame_000000.pcd");
    std::filesystem::remove_all(dir);
    return f;
  }();
  hmr::LidarHmrNet::setThreads(1);
  // As hmr run gives the network to the pipeline (a non-owning pointer to the static network).
  const hmr::BodyNetwork network = hmr::app::bodyNetwork(
      std::shared_ptr<const hmr::LidarHmrNet>(&net(), [](const hmr::LidarHmrNet*) {}));
  hmr::PipelineOptions options;
  options.engine = hmr::PersonEngine::kLidarHmr;
  hmr::Executor pool(2);
  std::size_t persons = 0;
  for (auto _ : state) {
    const hmr::FrameResult r =
        hmr::processFrame(frame, *model(), nullptr, options, hmr::Control(&pool), network);
    persons = r.persons.size();
  }
  state.counters["persons"] = static_cast<double>(persons);
  state.counters["persons_per_s"] =
      benchmark::Counter(static_cast<double>(persons) * static_cast<double>(state.iterations()),
                         benchmark::Counter::kIsRate);
  state.SetLabel(weightsLabel());
}
BENCHMARK(BM_RunFrameLidarHmr)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  benchmark::AddCustomContext("blas", hmr::LidarHmrNet::blasLibrary());
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}

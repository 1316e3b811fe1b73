// The studio's refit loop, stage by stage. Targets (issue 26): a drag refit >= 15 Hz (<= 66 ms),
// a final refit <= 150 ms (the correction refit, hmr/solve/refit.h, with one correction far
// enough for the turned hypotheses: the final refit's worst case). One drag step is a refit on the
// worker (Drag) plus, on the GUI thread, the person's scene layer (Layer) and a render of the front
// and side views (ViewRender, 800x480).
#include <benchmark/benchmark.h>

#include <random>

#include "bench_motions.h"
#include "document.h"
#include "hmr/body/model_npz.h"
#include "hmr/core/random.h"
#include "hmr/sim/synth.h"
#include "hmr/widgets/renderer.h"

namespace {

std::shared_ptr<const hmr::BodyModel> model() {
  static auto m = std::make_shared<const hmr::BodyModel>(hmr::loadBodyModel(HMR_TEST_MODEL));
  return m;
}

const hmr::studio::Document& document() {
  static const hmr::studio::Document d = [] {
    hmr::studio::DocumentOptions o;  // as hmr-studio sets them (the defaults)
    return hmr::studio::Document(model(),
                                 std::make_shared<const hmr::PosePrior>(
                                     hmr::PosePrior::load(HMR_SOURCE_RESOURCES "/pose_prior.npz")),
                                 o);
  }();
  return d;
}

// Persons as the studio holds them after the engine: body near the truth, a dragged wrist.
const std::vector<hmr::studio::StudioPerson>& persons() {
  static const std::vector<hmr::studio::StudioPerson> out = [] {
    const hmr::MotionLibrary lib = hmr::bench::sharedMotionsOrNone(*model());
    const hmr::PoseSampler sampler(&lib, 10);
    std::mt19937_64 rng(5);
    std::vector<hmr::studio::StudioPerson> v;
    for (int i = 0; i < 6; ++i) {
      const hmr::PersonSample s =
          hmr::synthesizePerson(*model(), sampler, hmr::builtinSensor("hdl64e"),
                                hmr::PersonSynthOptions{}, 700 + static_cast<std::uint64_t>(i));
      hmr::studio::StudioPerson p;
      p.result.reconstructed = true;
      p.result.params = s.params;
      for (int q = 0; q < 72; ++q) p.result.params.pose.data()[q] += hmr::gaussian(rng, 0.05);
      p.reference = p.result.params;
      const hmr::BodyOutput body = model()->forward(p.result.params);
      p.result.joints = body.joints;
      p.result.vertices = body.vertices;
      p.result.crop.points = s.points;
      const int wrist = 20;
      p.keypoints.row(wrist) = s.joints.row(wrist) + Eigen::RowVector3d(0.1, 0.1, 0.1);
      p.user_set[wrist] = true;
      v.push_back(std::move(p));
    }
    return v;
  }();
  return out;
}

void BM_StudioRefitDrag(benchmark::State& state) {
  std::size_t i = 0;
  for (auto _ : state)
    benchmark::DoNotOptimize(
        document().refit(persons()[i++ % persons().size()], hmr::RefitMode::kDrag).fit.final_cost);
}
BENCHMARK(BM_StudioRefitDrag)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_StudioRefit(benchmark::State& state) {
  std::size_t i = 0;
  for (auto _ : state)
    benchmark::DoNotOptimize(
        document().refit(persons()[i++ % persons().size()], hmr::RefitMode::kFinal).fit.final_cost);
}
BENCHMARK(BM_StudioRefit)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_StudioLayer(benchmark::State& state) {
  std::size_t i = 0;
  for (auto _ : state)
    benchmark::DoNotOptimize(
        hmr::widgets::personLayer(persons()[i++ % persons().size()].result, {}, *model())
            .metrics.self_mpere);
}
BENCHMARK(BM_StudioLayer)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_StudioViewRender(benchmark::State& state) {
  hmr::widgets::SceneData scene;
  scene.faces = model()->data().faces;
  scene.persons.push_back(hmr::widgets::personLayer(persons()[0].result, {}, *model()));
  for (const auto& q : persons()[0].result.crop.points) {
    scene.persons[0].points.push_back(static_cast<int>(scene.cloud.size()));
    scene.cloud.points.push_back(q);
  }
  scene.point_owner.assign(scene.cloud.size(), 0);
  hmr::widgets::LayerOptions layers;
  layers.mpere_colours = layers.skeletons = true;
  hmr::widgets::Renderer renderer(800, 480);
  const auto panels = hmr::widgets::mperePanels(scene, 0, layers);
  std::size_t i = 0;
  for (auto _ : state) {
    scene.persons[0].vertices = persons()[i++ % persons().size()].result.vertices;
    renderer.setPanels(scene, panels);
    renderer.render();
    benchmark::DoNotOptimize(renderer.capture().rgb.data());
  }
}
BENCHMARK(BM_StudioViewRender)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();

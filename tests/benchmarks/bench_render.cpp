// Headless rendering (widgets/): one 1920x1080 view of a generated HDL-64E frame with 8 people,
// from the frame and its results to a PNG file: scene building (meshes from the parameters,
// per-face MPERE against the ground truth, ground mask, point ownership), VTK actors, drawing
// and PNG writing. The body model and the frame are loaded once, outside the timing.
#include <benchmark/benchmark.h>

#include <cmath>
#include <filesystem>

#include "bench_motions.h"
#include "hmr/body/model_npz.h"
#include "hmr/frame/reader.h"
#include "hmr/plugins/builtin_readers.h"
#include "hmr/scene/pipeline.h"
#include "hmr/sim/pose_sampler.h"
#include "hmr/sim/synth.h"
#include "hmr/widgets/renderer.h"

namespace {

struct Data {
  hmr::BodyModel model = hmr::loadBodyModel(HMR_TEST_MODEL);
  hmr::Frame frame;
  hmr::FrameResult result;
  std::filesystem::path dir = std::filesystem::temp_directory_path() / "hmr_bench_render";
  Data() {
    hmr::builtinReaders();
    const hmr::MotionLibrary motions = hmr::bench::sharedMotionsOrNone(model);
    hmr::SceneSynthOptions o;
    o.persons = 8;
    o.seed = 21;
    std::filesystem::remove_all(dir);
    hmr::writeScene(dir / "scene", model, &motions, hmr::builtinSensor("hdl64e"), o);
    const auto refs = hmr::enumerateFrames(dir / "scene");
    frame = hmr::ReaderRegistry::global().read(refs.front().cloud);
    if (refs.front().annotate) refs.front().annotate(frame);
    for (const hmr::PersonAnnotation& a : frame.persons) {  // results: perturbed ground truth
      hmr::PersonResult p;
      p.id = a.id;
      p.box = *a.box;
      p.reconstructed = true;
      p.params = *a.params;
      for (int j = 1; j < hmr::kNumJoints; ++j) p.params.pose(j, 0) += 0.1 * std::sin(j + a.id);
      p.joints = model.forward(p.params).joints;
      p.annotation_id = a.id;
      result.persons.push_back(p);
    }
  }
  ~Data() { std::filesystem::remove_all(dir); }
};

Data& data() {
  static Data d;
  return d;
}

void renderOnce(hmr::widgets::Renderer& renderer, const std::string& view) {
  Data& d = data();
  const hmr::widgets::SceneData scene = hmr::widgets::buildScene(d.frame, d.result, d.model);
  hmr::widgets::LayerOptions layers;
  const auto panels = view == "scene" ? hmr::widgets::scenePanels(scene, layers)
                                      : hmr::widgets::sheetPanels(scene, layers, 1920, 1080);
  renderer.setPanels(scene, panels);
  renderer.render();
  hmr::widgets::writePng(d.dir / (view + ".png"), renderer.capture());
}

// The view of `hmr render --view scene`, the renderer (OpenGL context) made once.
void BM_RenderScene1080p(benchmark::State& state) {
  data();
  hmr::widgets::Renderer renderer(1920, 1080);
  for (auto _ : state) renderOnce(renderer, "scene");
}
BENCHMARK(BM_RenderScene1080p)->Unit(benchmark::kMillisecond)->UseRealTime();

// The same with a fresh headless context each time (what one `hmr render` call pays).
void BM_RenderScene1080pFreshContext(benchmark::State& state) {
  data();
  for (auto _ : state) {
    hmr::widgets::Renderer renderer(1920, 1080);
    renderOnce(renderer, "scene");
  }
}
BENCHMARK(BM_RenderScene1080pFreshContext)->Unit(benchmark::kMillisecond)->UseRealTime();

// The report sheet of the 8 persons (16 panels, MPERE colours).
void BM_RenderSheet1080p(benchmark::State& state) {
  data();
  hmr::widgets::Renderer renderer(1920, 1080);
  for (auto _ : state) renderOnce(renderer, "sheet");
}
BENCHMARK(BM_RenderSheet1080p)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();

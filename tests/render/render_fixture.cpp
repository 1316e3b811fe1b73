// Writes the fixed data the render tests draw: a generated HDL-64E frame with 8 people
// (hmr-scene layout, ground truth included) and a results folder made from the ground truth with
// a fixed, deterministic pose perturbation, so the drawings do not change when the engine's
// fitting does (only the simulator, the body model or the scene layer change them). People take
// the generator's procedural poses (no motion clips), so a clone without ../shared renders them.
//   render_fixture DIR   ->  DIR/scene/frame_000000.pcd (+ .gt.json), DIR/results/frame_000000.json
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "hmr/body/model_npz.h"
#include "hmr/core/error.h"
#include "hmr/frame/reader.h"
#include "hmr/io/json_file.h"
#include "hmr/plugins/builtin_readers.h"
#include "hmr/scene/pipeline.h"
#include "hmr/sim/synth.h"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: render_fixture DIR\n");
    return 2;
  }
  try {
    hmr::builtinReaders();
    const std::filesystem::path dir = argv[1];
    const hmr::BodyModel model = hmr::loadBodyModel(HMR_TEST_MODEL);
    hmr::SceneSynthOptions o;
    o.persons = 8;
    o.frames = 1;
    o.seed = 21;
    o.clutter = hmr::SceneClutter::kBoxes;  // the scene of the baselines
    hmr::writeScene(dir / "scene", model, nullptr, hmr::builtinSensor("hdl64e"), o);
    const std::vector<hmr::FrameRef> refs = hmr::enumerateFrames(dir / "scene");
    hmr::Frame frame = hmr::ReaderRegistry::global().read(refs.front().cloud);
    if (refs.front().annotate) refs.front().annotate(frame);
    hmr::FrameResult result;
    result.id = refs.front().id;
    result.source = refs.front().cloud.string();
    result.reader = frame.reader;
    result.finder = "boxes";
    result.body_model = "openbody.npz";
    result.points = frame.cloud.size();
    result.origin = frame.cloud.origin;
    for (const hmr::PersonAnnotation& a : frame.persons) {
      if (!a.params || !a.box) continue;
      hmr::PersonResult p;
      p.id = a.id;
      p.box = *a.box;
      p.num_points = a.num_points;
      p.distance = a.box->center.head<2>().norm();
      p.reconstructed = true;
      p.params = *a.params;
      for (int j = 1; j < hmr::kNumJoints; ++j)  // a fixed "fit error" of up to ~0.15 rad
        for (int c = 0; c < 3; ++c)
          p.params.pose(j, c) += 0.15 * std::sin(1.7 * j + 2.3 * c + a.id);
      p.joints = model.forward(p.params).joints;
      p.engine = "ground-truth+perturbation";
      p.annotation_id = a.id;
      result.persons.push_back(p);
    }
    hmr::writeJsonFile(dir / "results" / (result.id + ".json"), hmr::frameResultToJson(result));
    std::printf("render_fixture: %zu persons in %s\n", result.persons.size(), dir.c_str());
  } catch (const hmr::Error& e) {
    std::fprintf(stderr, "render_fixture: error: %s\n", e.what());
    return 1;
  }
  return 0;
}

// hmr render INPUT --out FILE.png: a frame (any reader), its people and their bodies drawn
// headless through the scene layer (widgets/), with no X server.
#include <fmt/format.h>

#include <chrono>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>

#include "commands.h"
#include "hmr/body/model_npz.h"
#include "hmr/core/error.h"
#include "hmr/core/executor.h"
#include "hmr/io/json_file.h"
#include "hmr/scene/batch.h"
#include "hmr/scene/frame_source.h"
#include "hmr/widgets/renderer.h"

namespace hmr::cli {
namespace {

struct RenderArgs {
  std::vector<std::string> inputs;
  std::filesystem::path out, results, model, pose_prior;
  std::string frame, view = "scene", size, colour = "height", camera = "behind", engine = "auto";
  std::filesystem::path weights;
  int person = -1;
  bool person_given = false, no_ground = false, no_meshes = false, skeletons = false,
       wireframe = false, no_boxes = false, quiet = false, edges = false, zup = false,
       mpere_edges = false;
  std::string title;
  float point_size = 0;
  double opacity = 1, mpere_max = 0.25;
  int heading_starts = 4, threads = 2, cell = 360;
};

std::pair<int, int> parseSize(const std::string& text, const std::string& view) {
  if (text.empty()) {  // defaults per view
    if (view == "person") return {1500, 700};
    if (view == "mpere") return {1200, 800};
    if (view == "meshes") return {0, 0};  // --cell per view
    return {1920, 1080};
  }
  int w = 0, h = 0, used = 0;
  if (std::sscanf(text.c_str(), "%dx%d%n", &w, &h, &used) != 2 ||
      used != static_cast<int>(text.size()) || w < 16 || h < 16 || w > 8192 || h > 8192)
    throw InputError(fmt::format("--size '{}': expected WxH, 16 to 8192 pixels each", text));
  return {w, h};
}

// --view meshes: OBJ/PLY files in columns (A+B: points over a mesh), front above, side below.
void renderMeshes(const RenderArgs& a, int width, int height, widgets::LayerOptions layers) {
  std::vector<std::vector<std::string>> columns;
  std::vector<std::string> labels;
  for (const std::string& arg : a.inputs) {
    std::vector<std::string> group;
    if (std::filesystem::exists(arg)) {
      group.push_back(arg);
    } else {
      std::stringstream spec(arg);
      for (std::string part; std::getline(spec, part, '+');) group.push_back(part);
    }
    for (const std::string& f : group) {
      if (!std::filesystem::exists(f)) throw InputError(fmt::format("{}: no such file", f));
    }
    labels.push_back((columns.empty() && !a.title.empty() ? a.title + "\n" : std::string()) +
                     std::filesystem::path(group.back()).filename().string());
    columns.push_back(group);
  }
  const widgets::SceneData scene = widgets::meshColumns(columns, a.zup);
  if (width == 0) {
    width = a.cell * static_cast<int>(columns.size());
    height = 2 * a.cell;
  }
  layers.point_size = a.point_size > 0 ? a.point_size : widgets::kPersonPointSize;
  widgets::Renderer renderer(width, height);
  renderer.setPanels(scene, widgets::columnPanels(scene, labels, layers));
  renderer.render();
  widgets::writePng(a.out, renderer.capture());
}

void renderCommand(const RenderArgs& a) {
  const auto start = std::chrono::steady_clock::now();
  if (a.view != "scene" && a.view != "person" && a.view != "mpere" && a.view != "sheet" &&
      a.view != "meshes")
    throw InputError(
        fmt::format("--view '{}': expected scene, person, mpere, sheet or meshes", a.view));
  const auto [width, height] = parseSize(a.size, a.view);
  widgets::LayerOptions layers;
  layers.colour = widgets::colourModeFromName(
      a.view == "meshes" && a.colour == "height" ? std::string("solid") : a.colour);
  layers.edges = a.edges;
  layers.point_size = a.point_size > 0    ? a.point_size
                      : a.view == "scene" ? widgets::kScenePointSize
                                          : widgets::kPersonPointSize;
  layers.ground = !a.no_ground;
  layers.meshes = !a.no_meshes;
  layers.skeletons = a.skeletons;
  layers.wireframe = a.wireframe;
  layers.boxes = !a.no_boxes;
  layers.mesh_opacity = a.opacity;
  layers.mpere_max = a.mpere_max;
  layers.mpere_edges = a.mpere_edges;
  if (a.camera != "behind" && a.camera != "top")
    throw InputError(fmt::format("--camera '{}': expected behind or top", a.camera));
  if (a.out.extension() != ".png")
    throw InputError(fmt::format("--out {}: expected a .png file", a.out.string()));

  if (a.view == "meshes") {
    renderMeshes(a, width, height, layers);
    return;
  }
  if (a.inputs.size() != 1)
    throw InputError(
        fmt::format("--view {} draws one frame: got {} inputs", a.view, a.inputs.size()));
  const FrameSource source({FrameSource::pick(a.inputs.front(), a.frame)}, a.results);
  const FrameRef& ref = source.ref(0);
  Frame frame = source.read(0);
  const BodyModel model = loadBodyModel(resolveModelPath(a.model));
  FrameResult result;
  if (!a.results.empty()) {
    std::optional<FrameResult> cached = source.result(0);
    if (!cached)
      throw InputError(fmt::format("--results {}: no result for frame {} ({} is missing)",
                                   a.results.string(), ref.id,
                                   source.resultFile(0).filename().string()));
    result = std::move(*cached);
  } else {
    const PosePrior prior = PosePrior::load(resolvePosePriorPath(a.pose_prior));
    PipelineOptions options;
    options.heading_starts = a.heading_starts;
    options.engine = resolveEngine(a.engine, a.weights);
    requireValidOptions(options.Check(), {{"heading_starts", "--heading-starts"}});
    Executor pool(a.threads);
    const std::optional<PersonVerifier> verifier = loadVerifier({});
    const BodyNetwork network = loadNetwork(options.engine, resolveModelPath(a.model), a.weights);
    if (!a.quiet) fmt::print("engine: {} (the bodies of {})\n", engineName(options.engine), ref.id);
    result = processFrame(frame, model, &prior, options, Control{&pool}, network,
                          verifier ? &*verifier : nullptr);
  }
  const widgets::SceneData scene = widgets::buildScene(std::move(frame), result, model);

  std::size_t person = 0;
  if (a.view == "person" || a.view == "mpere") {
    if (a.person_given) {
      person = widgets::personIndex(scene, a.person);
    } else {
      std::size_t k = 0;
      while (k < scene.persons.size() && !scene.persons[k].reconstructed) ++k;
      if (k == scene.persons.size())
        throw InputError(
            fmt::format("{}: no reconstructed person to draw (--view {})", ref.id, a.view));
      person = k;
    }
  } else if (a.person_given) {
    widgets::personIndex(scene, a.person);  // refuses an id not in the frame
  }
  std::vector<widgets::Panel> panels;
  if (a.view == "scene") {
    panels = widgets::scenePanels(scene, layers);
    if (a.camera == "top") panels.front().camera = widgets::CameraPreset::kSceneTop;
    panels.front().caption =
        fmt::format("{}: {} points, {} persons", ref.id, scene.cloud.size(), scene.persons.size());
  } else if (a.view == "person") {
    panels = widgets::personPanels(scene, person, layers);
  } else if (a.view == "mpere") {
    panels = widgets::mperePanels(scene, person, layers);
  } else {
    panels = widgets::sheetPanels(scene, layers, width, height);
    if (panels.empty()) throw InputError(ref.id + ": no reconstructed person for the sheet");
  }
  widgets::Renderer renderer(width, height);
  renderer.setPanels(scene, panels);
  renderer.render();
  widgets::writePng(a.out, renderer.capture());
  if (!a.quiet) {
    fmt::print("wrote {} ({}x{}, view {}, {} persons) in {:.2f} s\n", a.out.string(), width, height,
               a.view, scene.persons.size(),
               std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  }
}

}  // namespace

void addRenderCommand(CLI::App& app) {
  auto a = std::make_shared<RenderArgs>();
  CLI::App* cmd = app.add_subcommand(
      "render", "Render a frame, its people and bodies to a PNG, headless (no X server)");
  cmd->add_option("input", a->inputs,
                  "A frame file, or a sequence or dataset folder; --view meshes: OBJ/PLY files, "
                  "one column each (A+B: A and B in one column)")
      ->required();
  cmd->add_option("--out", a->out, "Output PNG")->required();
  cmd->add_option("--results", a->results,
                  "Results folder of hmr run (default: run the engine on the frame)");
  cmd->add_option("--frame", a->frame, "Frame id in a folder (default: the first)");
  cmd->add_option("--view", a->view, "scene, person (front, side, top), mpere, sheet or meshes")
      ->capture_default_str();
  cmd->add_option("--person", a->person, "Person id (person and mpere views; default: first)");
  cmd->add_option("--size", a->size, "Image size WxH (default 1920x1080; person 1500x700)");
  cmd->add_option("--colour", a->colour, "Points: height, intensity, range, segment or confidence")
      ->capture_default_str();
  cmd->add_option("--camera", a->camera, "Scene view: behind (the sensor) or top")
      ->capture_default_str();
  cmd->add_option("--point-size", a->point_size,
                  "Point size in pixels (default 2 for the scene view, 4 for a person's views, as "
                  "in the studio and hmr-view)");
  cmd->add_option("--opacity", a->opacity, "Mesh opacity")->check(CLI::Range(0.0, 1.0));
  cmd->add_option("--mpere-max", a->mpere_max, "Top of the edge-error colour scale")
      ->capture_default_str();
  cmd->add_flag("--no-ground", a->no_ground, "Hide ground points");
  cmd->add_flag("--no-meshes", a->no_meshes, "Hide body meshes");
  cmd->add_flag("--no-boxes", a->no_boxes, "Hide person boxes");
  cmd->add_flag("--skeletons", a->skeletons, "Draw skeletons");
  cmd->add_flag("--edges", a->edges, "Draw triangle edges over meshes");
  cmd->add_flag("--mpere-edges", a->mpere_edges,
                "mpere and sheet views: colour each mesh edge by its own error (faces plain)");
  cmd->add_flag("--zup", a->zup, "--view meshes: the files are in the sensor frame (z up)");
  cmd->add_option("--cell", a->cell, "--view meshes without --size: pixels per view")
      ->check(CLI::Range(32, 2048))
      ->capture_default_str();
  cmd->add_option("--title", a->title, "--view meshes: caption of the first column");
  cmd->add_flag("--wireframe", a->wireframe, "Meshes as wireframes");
  addEngineOptions(cmd, a->engine, a->weights, "Without --results: ");
  cmd->add_option("--heading-starts", a->heading_starts,
                  "Without --results: starting headings of the points-only fit")
      ->capture_default_str();
  cmd->add_option("--threads", a->threads, "Worker threads (without --results)")
      ->check(CLI::Range(1, 256))
      ->capture_default_str();
  cmd->add_option("--model", a->model, "SMPL-layout .npz (default: the built OpenBody model)");
  cmd->add_option("--pose-prior", a->pose_prior, "Pose prior .npz (default: resources/)");
  cmd->add_flag("--quiet", a->quiet, "Print nothing on success");
  cmd->callback([a, cmd] {
    a->person_given = cmd->count("--person") > 0;
    try {
      renderCommand(*a);
    } catch (const InputError& e) {
      // Bad input: one line and exit status 2 (CLI11 prints nothing for RuntimeError).
      std::fprintf(stderr, "hmr render: error: %s\n", e.what());
      throw CLI::RuntimeError(2);
    }
  });
}

}  // namespace hmr::cli

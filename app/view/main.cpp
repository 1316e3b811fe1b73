// hmr-view: the light viewer. A GLFW window (X11) with Dear ImGui panels over the scene layer
// (widgets/): VTK draws into the GLFW context, ImGui on top. Opens a frame, a sequence or a
// dataset folder, optionally with a results folder of `hmr run` (no engine runs here: playback
// must hold the sensor rate). `--frames N --screenshot FILE.png` renders N frames and exits.
#define GL_GLEXT_PROTOTYPES 1  // glBindFramebuffer from libOpenGL (glvnd)
#define GLFW_INCLUDE_GLEXT
#include <GLFW/glfw3.h>
#include <backends/imgui_impl_glfw.h>
#include <backends/imgui_impl_opengl3.h>
#include <fmt/format.h>
#include <imgui.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <exception>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <thread>
#include <vector>

#include "hmr/body/model_npz.h"
#include "hmr/core/error.h"
#include "hmr/frame/reader.h"
#include "hmr/io/json_file.h"
#include "hmr/plugins/builtin_readers.h"
#include "hmr/scene/frame_source.h"
#include "hmr/scene/pipeline.h"
#include "hmr/widgets/renderer.h"
#include "resources.h"

namespace {

using Clock = std::chrono::steady_clock;

// Reads a frame with its result (the points alone when there is none) and builds its scene.
hmr::widgets::SceneData readScene(const hmr::FrameSource& source, std::size_t i,
                                  const hmr::BodyModel& model) {
  return hmr::widgets::buildScene(source.read(i), source.result(i).value_or(hmr::FrameResult{}),
                                  model);
}

// Builds the scenes of the frames after the current one on a worker thread, so that playback
// finds them ready and the UI thread never reads or builds. Holds at most kAhead scenes.
class Prefetcher {
 public:
  static constexpr int kAhead = 6;
  Prefetcher(const hmr::FrameSource& source, const hmr::BodyModel& model)
      : source_(source), model_(model), worker_([this] { run(); }) {}
  ~Prefetcher() {
    {
      std::lock_guard lock(mutex_);
      stop_ = true;
    }
    cv_.notify_all();
    worker_.join();
  }
  // The scene of frame `index` (waits when it is not built yet); the worker then builds ahead.
  hmr::widgets::SceneData take(int index) {
    std::unique_lock lock(mutex_);
    want_ = index;
    cv_.notify_all();
    cv_.wait(lock, [&] { return ready_.count(index) > 0 || error_; });
    if (error_) std::rethrow_exception(error_);
    hmr::widgets::SceneData scene = std::move(ready_[index]);
    ready_.erase(index);
    want_ = (index + 1) % size();
    cv_.notify_all();
    return scene;
  }
  double buildMs() {  // mean worker time per scene (read + build)
    std::lock_guard lock(mutex_);
    return built_ ? build_ms_ / built_ : 0;
  }

 private:
  int size() const { return static_cast<int>(source_.size()); }
  void run() {
    std::unique_lock lock(mutex_);
    while (!stop_) {
      // Keep only the window [want_, want_ + kAhead); build its first missing frame.
      const int n = size(), ahead = std::min(kAhead, n);
      for (auto it = ready_.begin(); it != ready_.end();)
        it = (it->first - want_ + n) % n < ahead ? std::next(it) : ready_.erase(it);
      int next = -1;
      for (int k = 0; k < ahead && next < 0; ++k)
        if (!ready_.count((want_ + k) % n)) next = (want_ + k) % n;
      if (next < 0 || error_) {
        cv_.wait(lock);
        continue;
      }
      lock.unlock();
      const auto start = Clock::now();
      std::optional<hmr::widgets::SceneData> scene;
      std::exception_ptr error;
      try {
        scene = readScene(source_, static_cast<std::size_t>(next), model_);
      } catch (...) {
        error = std::current_exception();
      }
      const double ms = std::chrono::duration<double, std::milli>(Clock::now() - start).count();
      lock.lock();
      if (error) {
        error_ = error;
      } else {
        ready_[next] = std::move(*scene);
        build_ms_ += ms;
        ++built_;
      }
      cv_.notify_all();
    }
  }
  const hmr::FrameSource& source_;
  const hmr::BodyModel& model_;
  std::mutex mutex_;
  std::condition_variable cv_;
  std::map<int, hmr::widgets::SceneData> ready_;
  int want_ = 0;
  bool stop_ = false;
  std::exception_ptr error_;
  double build_ms_ = 0;
  int built_ = 0;
  std::thread worker_;  // last: starts after the members above
};

struct Viewer {
  hmr::FrameSource source;  // the frames and the results folder
  const hmr::BodyModel* model = nullptr;
  std::unique_ptr<Prefetcher> prefetch;
  int current = -1;
  hmr::widgets::SceneData scene;
  hmr::widgets::LayerOptions layers;
  int colour = 0;     // index into kColours
  int selected = -1;  // index into scene.persons
  bool playing = false, help = false, dirty = true;
  double last_load_ms = 0;  // how long the UI thread waited for the scene

  void load(int index) {
    const auto start = Clock::now();
    current = index;
    scene = prefetch->take(index);
    if (selected >= static_cast<int>(scene.persons.size())) selected = -1;
    dirty = true;
    last_load_ms = std::chrono::duration<double, std::milli>(Clock::now() - start).count();
  }

  std::vector<hmr::widgets::Panel> panels() const {
    std::vector<hmr::widgets::Panel> p = hmr::widgets::scenePanels(scene, layers);
    p.front().highlight = selected;
    if (selected < 0) return p;
    // The selected person's front and side on the right third.
    p.front().x1 = 2.0 / 3;
    auto views = hmr::widgets::mperePanels(scene, static_cast<std::size_t>(selected), layers);
    views[0].x0 = views[1].x0 = 2.0 / 3;
    views[0].x1 = views[1].x1 = 1.0;
    views[0].y0 = 0.5;
    views[1].y1 = 0.5;
    views[1].caption = "side";
    p.push_back(views[0]);
    p.push_back(views[1]);
    return p;
  }
};

// The rate playback held: sensor frames shown per second from the second to the last (the first
// builds the actors and compiles the shaders), and the intervals longer than a period + 10%.
void printPlayback(const std::vector<Clock::time_point>& shown) {
  if (shown.size() < 3) return;
  int late = 0;
  double longest = 0;
  for (std::size_t k = 2; k < shown.size(); ++k) {
    const double ms = std::chrono::duration<double, std::milli>(shown[k] - shown[k - 1]).count();
    late += ms > 110 ? 1 : 0;
    longest = std::max(longest, ms);
  }
  const double seconds = std::chrono::duration<double>(shown.back() - shown[1]).count();
  std::printf(
      "hmr-view: played %zu frames at %.2f Hz (sensor rate 10 Hz); %d of %zu intervals "
      "over 110 ms, the longest %.0f ms\n",
      shown.size() - 1, static_cast<double>(shown.size() - 2) / seconds, late, shown.size() - 2,
      longest);
}

constexpr const char* kColours[] = {"height", "intensity", "range", "segment", "confidence"};

void keys(Viewer& v) {
  const ImGuiIO& io = ImGui::GetIO();
  if (io.WantCaptureKeyboard) return;
  const int n = static_cast<int>(v.source.size());
  if (ImGui::IsKeyPressed(ImGui::GetKeyIndex(ImGuiKey_Space))) v.playing = !v.playing;
  if (ImGui::IsKeyPressed(ImGui::GetKeyIndex(ImGuiKey_RightArrow))) v.load((v.current + 1) % n);
  if (ImGui::IsKeyPressed(ImGui::GetKeyIndex(ImGuiKey_LeftArrow))) v.load((v.current + n - 1) % n);
  for (int c = 0; c < static_cast<int>(std::size(kColours)); ++c) {
    if (ImGui::IsKeyPressed('1' + c)) {
      v.colour = c;
      v.layers.colour = hmr::widgets::colourModeFromName(kColours[c]);
      v.dirty = true;
    }
  }
  if (ImGui::IsKeyPressed('G')) v.layers.ground = !v.layers.ground, v.dirty = true;
  if (ImGui::IsKeyPressed('M')) v.layers.meshes = !v.layers.meshes, v.dirty = true;
  if (ImGui::IsKeyPressed('B')) v.layers.boxes = !v.layers.boxes, v.dirty = true;
  if (ImGui::IsKeyPressed('H')) v.help = !v.help;
  if (ImGui::IsKeyPressed(ImGui::GetKeyIndex(ImGuiKey_Escape))) v.selected = -1, v.dirty = true;
}

void panels(Viewer& v) {
  ImGui::SetNextWindowPos(ImVec2(8, 8), ImGuiCond_FirstUseEver);
  ImGui::Begin("hmr-view", nullptr, ImGuiWindowFlags_AlwaysAutoResize);
  const int n = static_cast<int>(v.source.size());
  ImGui::Text("%s (%d/%d)", v.source.ref(static_cast<std::size_t>(v.current)).id.c_str(),
              v.current + 1, n);
  if (ImGui::Button(v.playing ? "Pause" : "Play")) v.playing = !v.playing;
  ImGui::SameLine();
  int f = v.current;
  if (ImGui::SliderInt("frame", &f, 0, n - 1) && f != v.current) v.load(f);
  ImGui::Separator();
  bool changed = false;
  changed |= ImGui::Combo("colour", &v.colour, kColours, static_cast<int>(std::size(kColours)));
  changed |= ImGui::Checkbox("ground (G)", &v.layers.ground);
  changed |= ImGui::Checkbox("meshes (M)", &v.layers.meshes);
  changed |= ImGui::Checkbox("boxes (B)", &v.layers.boxes);
  changed |= ImGui::Checkbox("skeletons", &v.layers.skeletons);
  changed |= ImGui::SliderFloat("point size", &v.layers.point_size, 1, 6);
  float opacity = static_cast<float>(v.layers.mesh_opacity);
  if (ImGui::SliderFloat("mesh opacity", &opacity, 0.1f, 1)) {
    v.layers.mesh_opacity = opacity;
    changed = true;
  }
  if (changed) {
    v.layers.colour = hmr::widgets::colourModeFromName(kColours[v.colour]);
    v.dirty = true;
  }
  ImGui::Separator();
  ImGui::Text("persons (select: front/side views)");
  for (std::size_t k = 0; k < v.scene.persons.size(); ++k) {
    const auto& p = v.scene.persons[k];
    if (ImGui::Selectable(
            fmt::format("{}: {} pts, {:.1f} m##{}", p.id, p.metrics.points, p.metrics.distance, k)
                .c_str(),
            v.selected == static_cast<int>(k))) {
      v.selected = v.selected == static_cast<int>(k) ? -1 : static_cast<int>(k);
      v.dirty = true;
    }
  }
  if (v.selected >= 0)
    ImGui::TextUnformatted(
        hmr::widgets::metricsText(v.scene.persons[static_cast<std::size_t>(v.selected)]).c_str());
  ImGui::Text("wait %.0f + scene %.0f ms; %.0f fps", v.last_load_ms, v.prefetch->buildMs(),
              ImGui::GetIO().Framerate);
  ImGui::Text("H: help");
  ImGui::End();
  if (v.help) {
    ImGui::Begin("Keyboard", &v.help, ImGuiWindowFlags_AlwaysAutoResize);
    ImGui::TextUnformatted(
        "Space      play / pause (10 Hz)\n"
        "Left/Right previous / next frame\n"
        "1 - 5      colour: height, intensity, range, segment, confidence\n"
        "G M B      ground, meshes, boxes on/off\n"
        "Esc        deselect the person\n"
        "H          this help");
    ImGui::End();
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"hmr-view: the light LiDAR-HMR viewer (GLFW + Dear ImGui over the scene layer)"};
  std::filesystem::path input, results, model_path, screenshot;
  int frames_to_render = 0, width = 1280, height = 720;
  app.add_option("input", input, "A frame file, a sequence folder or a dataset folder")->required();
  app.add_option("--results", results, "Results folder of hmr run (bodies, boxes)");
  app.add_option("--model", model_path,
                 "Body model .npz (default: $HMR_MODEL, else the shipped OpenBody)");
  bool realtime = false;
  app.add_option("--frames", frames_to_render,
                 "Render N frames, advancing one each, and exit (a smoke test)");
  app.add_flag("--realtime", realtime,
               "With --frames: play them at the sensor rate (10 Hz) as playback does and report "
               "the rate held");
  app.add_option("--screenshot,--out", screenshot, "With --frames: write the last frame here");
  app.add_option("--width", width)->capture_default_str();
  app.add_option("--height", height)->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  try {
    hmr::builtinReaders();
    Viewer v;
    v.source = hmr::FrameSource(input, results);
    const hmr::BodyModel model = hmr::loadBodyModel(hmr::app::resolveModelPath(model_path));
    v.model = &model;
    v.prefetch = std::make_unique<Prefetcher>(v.source, model);
    struct StopPrefetch {  // the worker stops before `model` goes, also when unwinding
      Viewer& v;
      ~StopPrefetch() { v.prefetch.reset(); }
    } stop_prefetch{v};
    if (!glfwInit()) throw hmr::IoError("hmr-view: cannot open a window (no X display?)");
    glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
    glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 2);
    glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
    glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
    GLFWwindow* window = glfwCreateWindow(width, height, "hmr-view", nullptr, nullptr);
    if (!window) throw hmr::IoError("hmr-view: cannot create an OpenGL 3.2 window");
    glfwMakeContextCurrent(window);
    // Every frame advances (the smoke test), or frames advance at the sensor rate.
    const bool step_mode = frames_to_render > 0 && !realtime;
    glfwSwapInterval(0);  // the loop waits for events or the next frame itself
    IMGUI_CHECKVERSION();
    ImGui::CreateContext();
    ImGui::GetIO().IniFilename = nullptr;
    ImGui_ImplGlfw_InitForOpenGL(window, true);
    ImGui_ImplOpenGL3_Init("#version 150");
    int fb_w = 0, fb_h = 0;
    glfwGetFramebufferSize(window, &fb_w, &fb_h);
    hmr::widgets::Renderer renderer(hmr::widgets::Renderer::CurrentContext{}, fb_w, fb_h);
    v.load(0);
    if (frames_to_render > 0) v.playing = true;
    constexpr auto kPeriod = std::chrono::milliseconds(100);  // the sensor rate, 10 Hz
    auto next_step = Clock::now();
    int rendered = 0;
    double step_ms_sum = 0, first_ms = 0;  // first: the actors made and shaders compiled
    std::vector<Clock::time_point> shown;  // when each sensor frame reached the window
    while (!glfwWindowShouldClose(window)) {
      // Sleep until an event or the next sensor frame instead of spinning, leaving the cores to
      // the scene worker and the rasteriser.
      if (step_mode) {
        glfwPollEvents();
      } else {
        // A change made by the last pass (a key, a click, a checkbox) is drawn at once.
        const double wait = v.dirty ? 0
                            : v.playing
                                ? std::chrono::duration<double>(next_step - Clock::now()).count()
                                : 0.25;
        if (wait > 0) glfwWaitEventsTimeout(wait);
        glfwPollEvents();
      }
      int w = 0, h = 0;
      glfwGetFramebufferSize(window, &w, &h);
      if (w != fb_w || h != fb_h) {
        fb_w = w;
        fb_h = h;
        renderer.resize(w, h);
        v.dirty = true;
      }
      const auto now = Clock::now();
      // Playback at the sensor rate (a frame a little late is made up by the next; one late by
      // more than a period restarts the schedule); in the smoke test every rendered frame
      // advances one.
      bool stepped = false;
      if (v.playing && (step_mode || now >= next_step)) {
        if (rendered > 0 || frames_to_render == 0)
          v.load((v.current + 1) % static_cast<int>(v.source.size()));
        next_step += kPeriod;
        if (next_step <= now) next_step = now + kPeriod;
        stepped = true;
      }
      const auto draw_start = Clock::now();
      if (v.dirty) {  // the scene is drawn again only when it changed
        renderer.setPanels(v.scene, v.panels());
        renderer.render();
        v.dirty = false;
      } else {
        renderer.present();
      }
      ImGui_ImplOpenGL3_NewFrame();
      ImGui_ImplGlfw_NewFrame();
      ImGui::NewFrame();
      keys(v);
      // A click in the scene (not on a panel of ImGui's) selects the person under it.
      if (ImGui::IsMouseClicked(0) && !ImGui::GetIO().WantCaptureMouse) {
        const ImVec2 m = ImGui::GetIO().MousePos;
        const ImVec2 scale = ImGui::GetIO().DisplayFramebufferScale;
        const Eigen::Vector2d at(m.x * scale.x, m.y * scale.y);
        if (renderer.panelAt(at) == 0) {
          const int point = hmr::widgets::pickPoint(renderer, 0, v.scene, at);
          v.selected = point < 0 ? -1 : v.scene.point_owner[static_cast<std::size_t>(point)];
          v.dirty = true;
        }
      }
      panels(v);
      ImGui::Render();
      glBindFramebuffer(GL_FRAMEBUFFER, 0);
      glViewport(0, 0, fb_w, fb_h);
      ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
      const double step_ms =
          v.last_load_ms +
          std::chrono::duration<double, std::milli>(Clock::now() - draw_start).count();
      if (!stepped && !step_mode) {  // a redraw for the panels (input, the FPS line)
        glfwSwapBuffers(window);
        continue;
      }
      step_ms_sum += step_ms;
      if (rendered == 0) first_ms = step_ms;
      ++rendered;
      if (frames_to_render > 0 && rendered >= frames_to_render) {
        shown.push_back(Clock::now());  // drawn (the screenshot below is not playback)
        if (!screenshot.empty()) {
          // Drawn again the way an unchanged scene is, over a cleared window: a screenshot
          // that shows the scene proves present() brought it back.
          glClearColor(1, 0, 1, 1);
          glClear(GL_COLOR_BUFFER_BIT);
          renderer.present();
          glBindFramebuffer(GL_FRAMEBUFFER, 0);
          glViewport(0, 0, fb_w, fb_h);
          ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
          hmr::widgets::Image image;
          image.width = fb_w;
          image.height = fb_h;
          std::vector<unsigned char> rgb(static_cast<std::size_t>(fb_w) * fb_h * 3);
          glPixelStorei(GL_PACK_ALIGNMENT, 1);
          glReadBuffer(GL_BACK);
          glReadPixels(0, 0, fb_w, fb_h, GL_RGB, GL_UNSIGNED_BYTE, rgb.data());
          image.rgb.resize(rgb.size());
          const std::size_t row = static_cast<std::size_t>(fb_w) * 3;
          for (int y = 0; y < fb_h; ++y)
            std::copy_n(rgb.data() + static_cast<std::size_t>(fb_h - 1 - y) * row, row,
                        image.rgb.data() + static_cast<std::size_t>(y) * row);
          hmr::widgets::writePng(screenshot, image);
        }
        std::printf(
            "hmr-view: %d frames, %.1f ms per frame (UI thread: wait for the scene + draw, "
            "mean), %.1f ms after the first; scenes read and built ahead on a worker in %.1f ms "
            "each\n",
            rendered, step_ms_sum / rendered,
            rendered > 1 ? (step_ms_sum - first_ms) / (rendered - 1) : step_ms_sum,
            v.prefetch->buildMs());
        if (realtime) printPlayback(shown);
        break;
      }
      glfwSwapBuffers(window);
      shown.push_back(Clock::now());
    }
    ImGui_ImplOpenGL3_Shutdown();
    ImGui_ImplGlfw_Shutdown();
    ImGui::DestroyContext();
    glfwDestroyWindow(window);
    glfwTerminate();
  } catch (const hmr::InputError& e) {
    std::fprintf(stderr, "hmr-view: error: %s\n", e.what());
    return 2;
  } catch (const hmr::Error& e) {
    std::fprintf(stderr, "hmr-view: error: %s\n", e.what());
    return 1;
  }
  return 0;
}

// The scene layer's renderer: panels assembled from the drawing pieces (drawing.h: colours,
// actors, cameras), kept while the layout stays (playback), and the headless OpenGL context
// (Mesa surfaceless EGL; see docs/figures.md).
// clang-format off
#include <vtk_glew.h>  // before any other OpenGL header
// clang-format on
#include "hmr/widgets/renderer.h"

#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <fmt/format.h>
#include <vtkActor.h>
#include <vtkActor2D.h>
#include <vtkCamera.h>
#include <vtkCellArray.h>
#include <vtkCellData.h>
#include <vtkCoordinate.h>
#include <vtkDoubleArray.h>
#include <vtkFloatArray.h>
#include <vtkGenericOpenGLRenderWindow.h>
#include <vtkLookupTable.h>
#include <vtkNew.h>
#include <vtkObjectFactory.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyDataMapper.h>
#include <vtkPolyDataNormals.h>
#include <vtkProperty.h>
#include <vtkRenderer.h>
#include <vtkRendererCollection.h>
#include <vtkScalarBarActor.h>
#include <vtkSmartPointer.h>
#include <vtkTextActor.h>
#include <vtkTextProperty.h>
#include <vtkUnsignedCharArray.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <optional>

#include "drawing.h"
#include "hmr/core/error.h"

namespace {

// vtkGenericOpenGLRenderWindow over a context VTK did not make. Debian's VTK initialises OpenGL
// through GLEW built for GLX: glewInit() loads every OpenGL function, then fails on its GLX part
// when no X display is current (a surfaceless EGL context). The OpenGL part is all VTK needs,
// so that failure is accepted here when OpenGL 3.2 was found.
class HmrRenderWindow : public vtkGenericOpenGLRenderWindow {
 public:
  static HmrRenderWindow* New();
  vtkTypeMacro(HmrRenderWindow, vtkGenericOpenGLRenderWindow) void OpenGLInitContext() override {
    this->ContextCreationTime.Modified();
    if (this->Initialized) return;
    const GLenum result = glewInit();
    if (result != GLEW_OK && !GLEW_VERSION_3_2) {
      vtkErrorMacro("OpenGL functions could not be loaded (GLEW error " << result << ")");
      return;
    }
    this->GlewInitValid = true;
    this->Initialized = true;
    this->MaximumHardwareLineWidth = 1;
    GLfloat range[2] = {1, 1};
    glGetFloatv(GL_ALIASED_LINE_WIDTH_RANGE, range);
    if (glGetError() == GL_NO_ERROR) this->MaximumHardwareLineWidth = range[1];
  }
  void Present() { this->BlitDisplayFramebuffersToHardware(); }
};
vtkStandardNewMacro(HmrRenderWindow);

}  // namespace

namespace hmr::widgets {

using namespace draw;  // drawing.h: colours, actors, cameras

ColourMode colourModeFromName(const std::string& name) {
  if (name == "height") return ColourMode::kHeight;
  if (name == "intensity") return ColourMode::kIntensity;
  if (name == "range") return ColourMode::kRange;
  if (name == "segment") return ColourMode::kSegment;
  if (name == "confidence") return ColourMode::kConfidence;
  if (name == "solid") return ColourMode::kSolid;
  throw InputError("--colour '" + name +
                   "': expected height, intensity, range, segment, confidence or solid");
}

namespace {

// What one panel drew, kept so that the next setPanels() with the same layout only refills the
// data arrays (points, colours, mesh vertices, lines, labels) and keeps actors and mappers.
struct Slot {
  vtkSmartPointer<vtkPolyData> poly;
  vtkSmartPointer<vtkProp> prop;
};
struct PanelCache {
  vtkSmartPointer<vtkRenderer> renderer;
  std::vector<Slot> slots;
  vtkSmartPointer<vtkTextActor> caption;
};

// Everything setPanels() decides the set of actors by; equal layouts: the actors can be reused
// (captions' texts and the cameras' orbits change without new actors).
struct PersonLayout {
  std::size_t markers = 0;
  bool edge_errors = false, reconstructed = false, vertices = false, face_errors = false;
  bool operator==(const PersonLayout&) const = default;
};
struct PanelLayout {
  double x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  CameraPreset camera = CameraPreset::kSceneBehind;
  int person = -1, highlight = -1;
  bool captioned = false, colour_bar = false;
  LayerOptions layers;
  bool operator==(const PanelLayout&) const = default;
};
struct Layout {
  int width = 0, height = 0;
  std::vector<PersonLayout> persons;
  std::vector<PanelLayout> panels;
  bool operator==(const Layout&) const = default;
};

Layout layoutOf(const SceneData& s, const std::vector<Panel>& panels, int width, int height) {
  Layout l{width, height, {}, {}};
  for (const PersonLayer& p : s.persons) {
    const Faces3& faces = p.faces.rows() > 0 ? p.faces : s.faces;
    l.persons.push_back({p.markers.size(), !p.edge_error.edges.empty(), p.reconstructed,
                         p.vertices.rows() > 0,
                         p.face_error.size() == static_cast<std::size_t>(faces.rows())});
  }
  for (const Panel& q : panels)
    l.panels.push_back({q.x0, q.y0, q.x1, q.y1, q.camera, q.person, q.highlight, !q.caption.empty(),
                        q.colour_bar, q.layers});
  return l;
}

}  // namespace

struct Renderer::Impl {
  std::optional<Layout> layout;  // layoutOf() what is drawn
  std::vector<PanelCache> cache;
  bool own_context = false;
  EGLDisplay display = EGL_NO_DISPLAY;
  EGLContext context = EGL_NO_CONTEXT;
  vtkSmartPointer<HmrRenderWindow> window;
  int width = 0, height = 0;

  void makeCurrent() {
    if (own_context) eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, context);
  }
  void startWindow() {
    window = vtkSmartPointer<HmrRenderWindow>::New();
    window->SetSize(width, height);
    window->SetIsDirect(true);
    window->SetSupportsOpenGL(true);
    window->SetIsCurrent(true);
    window->SetMultiSamples(0);
    if (own_context) window->SetFrameBlitModeToNoBlit();
    window->InitializeFromCurrentContext();
  }
};

Renderer::Renderer(int width, int height) : impl_(std::make_unique<Impl>()) {
  impl_->own_context = true;
  impl_->width = width;
  impl_->height = height;
  Impl& m = *impl_;
  m.display = eglGetPlatformDisplay(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
  EGLint major = 0, minor = 0;
  if (m.display == EGL_NO_DISPLAY || !eglInitialize(m.display, &major, &minor))
    throw IoError(
        "headless rendering: no Mesa surfaceless EGL display (packages libegl1, libegl-mesa0, "
        "libgl1-mesa-dri)");
  eglBindAPI(EGL_OPENGL_API);
  const EGLint config_attrs[] = {EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_NONE};
  EGLConfig config = nullptr;
  EGLint configs = 0;
  eglChooseConfig(m.display, config_attrs, &config, 1, &configs);
  const EGLint context_attrs[] = {EGL_CONTEXT_MAJOR_VERSION,
                                  3,
                                  EGL_CONTEXT_MINOR_VERSION,
                                  2,
                                  EGL_CONTEXT_OPENGL_PROFILE_MASK,
                                  EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT,
                                  EGL_NONE};
  m.context = eglCreateContext(m.display, configs > 0 ? config : EGL_NO_CONFIG_KHR, EGL_NO_CONTEXT,
                               context_attrs);
  if (m.context == EGL_NO_CONTEXT ||
      !eglMakeCurrent(m.display, EGL_NO_SURFACE, EGL_NO_SURFACE, m.context))
    throw IoError(
        fmt::format("headless rendering: cannot make an OpenGL 3.2 core context "
                    "(EGL error 0x{:x})",
                    eglGetError()));
  m.startWindow();
}

Renderer::Renderer(CurrentContext, int width, int height) : impl_(std::make_unique<Impl>()) {
  impl_->width = width;
  impl_->height = height;
  impl_->startWindow();
}

Renderer::~Renderer() {
  if (!impl_) return;
  impl_->makeCurrent();
  impl_->window->GetRenderers()->RemoveAllItems();
  impl_->window->Finalize();
  impl_->window = nullptr;
  if (impl_->own_context) {
    eglMakeCurrent(impl_->display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    eglDestroyContext(impl_->display, impl_->context);
  }
}

void Renderer::resize(int width, int height) {
  impl_->width = width;
  impl_->height = height;
  impl_->window->SetSize(width, height);
}

void Renderer::setPanels(const SceneData& s, const std::vector<Panel>& panels) {
  impl_->makeCurrent();
  vtkRenderWindow* window = impl_->window;
  Layout layout = layoutOf(s, panels, impl_->width, impl_->height);
  // Same layout as drawn (playback): keep every actor and mapper, refill their data only.
  const bool update = impl_->layout == layout && impl_->cache.size() == panels.size();
  vtkSmartPointer<vtkRenderer> overlay;
  if (!update) {
    impl_->cache.clear();
    window->GetRenderers()->RemoveAllItems();
    // Layer 0: a white background under the panels (a grid may leave cells empty) and the
    // panels; layer 1: captions over the whole window.
    window->SetNumberOfLayers(2);
    vtkNew<vtkRenderer> background;
    background->SetBackground(1, 1, 1);
    background->InteractiveOff();
    window->AddRenderer(background);
    overlay = vtkSmartPointer<vtkRenderer>::New();
    overlay->SetLayer(1);
    overlay->InteractiveOff();
  }
  for (std::size_t pi = 0; pi < panels.size(); ++pi) {
    const Panel& panel = panels[pi];
    PanelCache& pc = update ? impl_->cache[pi] : impl_->cache.emplace_back();
    if (!update) {
      pc.renderer = vtkSmartPointer<vtkRenderer>::New();
      pc.renderer->SetViewport(panel.x0, panel.y0, panel.x1, panel.y1);
      pc.renderer->SetBackground(1, 1, 1);
    }
    vtkRenderer* renderer = pc.renderer;
    std::size_t cursor = 0;
    // The next slot: a new one (its actor made by `make` and added) or the kept one.
    auto next = [&](auto make) -> Slot& {
      if (update) return pc.slots[cursor++];
      Slot& slot = pc.slots.emplace_back();
      slot.poly = vtkSmartPointer<vtkPolyData>::New();
      slot.prop = make(slot.poly.GetPointer());
      renderer->AddActor(slot.prop);
      ++cursor;
      return slot;
    };
    auto label = [&](const std::string& text, const Eigen::Vector3d& at, const Rgb& colour,
                     int size) {
      Slot& slot = next([&](vtkPolyData*) -> vtkSmartPointer<vtkProp> {
        return label3d(text, at, colour, size);
      });
      auto* actor = static_cast<vtkTextActor*>(slot.prop.GetPointer());
      actor->SetInput(text.c_str());
      actor->GetPositionCoordinate()->SetValue(at.x(), at.y(), at.z());
    };
    const LayerOptions& layers = panel.layers;
    const double vw = (panel.x1 - panel.x0) * impl_->width;
    const double vh = (panel.y1 - panel.y0) * impl_->height;
    const bool one = panel.person >= 0 && static_cast<std::size_t>(panel.person) < s.persons.size();
    if (layers.points) {
      Slot& slot = next(
          [&](vtkPolyData* poly) -> vtkSmartPointer<vtkProp> { return pointsActor(poly, layers); });
      fillPoints(slot.poly, s,
                 one ? &s.persons[static_cast<std::size_t>(panel.person)].points : nullptr, layers);
    }
    for (std::size_t k = 0; k < s.persons.size(); ++k) {
      if (one && k != static_cast<std::size_t>(panel.person)) continue;
      const PersonLayer& p = s.persons[k];
      if (layers.meshes && p.reconstructed && p.vertices.rows() > 0) {
        const bool coloured = meshColoured(s, p, layers);
        Slot& slot = next([&](vtkPolyData* poly) -> vtkSmartPointer<vtkProp> {
          return meshActor(poly, coloured, layers);
        });
        fillMesh(slot.poly, s, p, coloured);
      }
      if (layers.mpere_edges && p.reconstructed && !p.edge_error.edges.empty() &&
          p.edge_error.edges.back()[1] < p.vertices.rows()) {
        Slot& slot = next([&](vtkPolyData* poly) -> vtkSmartPointer<vtkProp> {
          vtkNew<vtkPolyDataMapper> mapper;
          mapper->SetInputData(poly);
          mapper->SetLookupTable(errorTable(layers.mpere_max));
          mapper->SetScalarModeToUseCellData();
          mapper->UseLookupTableScalarRangeOn();
          mapper->ScalarVisibilityOn();
          auto actor = vtkSmartPointer<vtkActor>::New();
          actor->SetMapper(mapper);
          actor->GetProperty()->SetLineWidth(1.5);
          actor->GetProperty()->LightingOff();
          return actor;
        });
        fillEdges(slot.poly, p.vertices, p.edge_error);
      }
      if (layers.skeletons && p.reconstructed) {
        std::vector<Eigen::Vector3d> bones;
        for (int j = 1; j < kNumJoints; ++j) {
          bones.push_back(p.joints.row(j).transpose());
          bones.push_back(p.joints.row(kSmplParents[static_cast<std::size_t>(j)]).transpose());
        }
        Slot& slot = next([&](vtkPolyData* poly) -> vtkSmartPointer<vtkProp> {
          return linesActor(poly, {0.1, 0.1, 0.1}, 3);
        });
        fillLines(slot.poly, bones);
        // Joint dots (yellow, outlined dark so that they stand out over the mesh's blue-white-red
        // and over the points) and the user's keypoints (red, the same outline).
        std::vector<Eigen::Vector3d> dots;
        std::vector<Rgb> dot_colours, outline;
        for (int j = 0; j < kNumJoints; ++j) {
          dots.push_back(p.joints.row(j).transpose());
          dot_colours.push_back({1.0, 0.85, 0.1});
        }
        for (const Eigen::Vector3d& m : p.markers) {
          dots.push_back(m);
          dot_colours.push_back({0.95, 0.1, 0.1});
        }
        outline.assign(dots.size(), Rgb{0.05, 0.05, 0.05});
        for (const bool inner : {false, true}) {
          Slot& dot_slot = next([&](vtkPolyData* poly) -> vtkSmartPointer<vtkProp> {
            LayerOptions big = layers;
            big.point_size = inner ? 8 : 12;
            auto actor = pointsActor(poly, big);
            actor->GetProperty()->LightingOff();
            return actor;
          });
          fillDots(dot_slot.poly, dots, inner ? dot_colours : outline);
        }
        if (layers.joint_names) {
          for (int j = 0; j < kNumJoints; ++j) {
            label(kSmplJointNames[static_cast<std::size_t>(j)], p.joints.row(j).transpose(),
                  {0.05, 0.05, 0.3}, 11);
          }
        }
      }
      if (layers.boxes && !one) {
        Slot& slot = next([&](vtkPolyData* poly) -> vtkSmartPointer<vtkProp> {
          return linesActor(poly, personColour(p.id),
                            static_cast<int>(k) == panel.highlight ? 5 : 2);
        });
        fillLines(slot.poly, boxEdges(p.box));
      }
      if (layers.labels && !one) {
        const Eigen::Vector3d top =
            p.box.center + Eigen::Vector3d(0, 0, 0.5 * p.box.size.z() + 0.35);
        label(std::to_string(p.id), top, personColour(p.id), 18);
      }
    }
    if (!update && panel.colour_bar && (layers.mpere_colours || layers.mpere_edges)) {
      vtkNew<vtkScalarBarActor> bar;
      bar->SetLookupTable(errorTable(layers.mpere_max));
      bar->SetTitle("MPERE");
      bar->SetNumberOfLabels(3);
      bar->SetLabelFormat("%.2f");
      bar->SetOrientationToVertical();
      bar->SetPosition(0.84, 0.08);
      bar->SetWidth(0.14);
      bar->SetHeight(0.6);
      bar->SetBarRatio(0.3);
      bar->UnconstrainedFontSizeOn();
      bar->GetTitleTextProperty()->SetColor(0.1, 0.1, 0.1);
      bar->GetTitleTextProperty()->SetFontSize(12);
      bar->GetTitleTextProperty()->ItalicOff();
      bar->GetLabelTextProperty()->SetColor(0.1, 0.1, 0.1);
      bar->GetLabelTextProperty()->SetFontSize(11);
      bar->GetLabelTextProperty()->ItalicOff();
      renderer->AddActor2D(bar);
    }
    if (!panel.caption.empty()) {  // on the overlay, so that it may run past the panel
      if (!update) {
        pc.caption = vtkSmartPointer<vtkTextActor>::New();
        pc.caption->GetTextProperty()->SetColor(0.08, 0.08, 0.08);
        pc.caption->GetTextProperty()->SetFontSize(std::clamp(static_cast<int>(vh / 24), 11, 22));
        pc.caption->GetTextProperty()->SetVerticalJustificationToTop();
        pc.caption->SetPosition(panel.x0 * impl_->width + 6, panel.y1 * impl_->height - 6);
        overlay->AddActor2D(pc.caption);
      }
      pc.caption->SetInput(panel.caption.c_str());
    }
    const double aspect = vw / std::max(1.0, vh);
    if (one) {
      framePerson(renderer, s, s.persons[static_cast<std::size_t>(panel.person)], panel, aspect);
    } else {
      frameScene(renderer, s, panel, aspect);
    }
    if (!update) window->AddRenderer(renderer);
  }
  if (!update) window->AddRenderer(overlay);
  impl_->layout = std::move(layout);
}

void Renderer::render() {
  impl_->makeCurrent();
  impl_->window->Render();
}

void Renderer::present() {
  impl_->makeCurrent();
  impl_->window->Present();
}

Image Renderer::capture() {
  impl_->makeCurrent();
  Image image;
  image.width = impl_->width;
  image.height = impl_->height;
  vtkNew<vtkUnsignedCharArray> pixels;
  impl_->window->GetPixelData(0, 0, image.width - 1, image.height - 1, 0, pixels, 0);
  image.rgb.resize(static_cast<std::size_t>(image.width) * image.height * 3);
  const std::size_t row = static_cast<std::size_t>(image.width) * 3;
  const unsigned char* src = pixels->GetPointer(0);
  for (int y = 0; y < image.height; ++y) {  // OpenGL's rows are bottom first
    std::copy_n(src + static_cast<std::size_t>(image.height - 1 - y) * row, row,
                image.rgb.data() + static_cast<std::size_t>(y) * row);
  }
  return image;
}

void Renderer::drawWith(const std::function<void(vtkRenderWindow*)>& draw) {
  impl_->makeCurrent();
  impl_->cache.clear();
  impl_->layout.reset();
  impl_->window->GetRenderers()->RemoveAllItems();
  impl_->window->SetNumberOfLayers(1);
  draw(impl_->window);
}

int Renderer::panelAt(const Eigen::Vector2d& pixel) const {
  const double x = pixel.x() / impl_->width, y = 1 - pixel.y() / impl_->height;
  for (std::size_t i = impl_->cache.size(); i-- > 0;) {
    const double* v = impl_->cache[i].renderer->GetViewport();
    if (x >= v[0] && x < v[2] && y >= v[1] && y < v[3]) return static_cast<int>(i);
  }
  return -1;
}

std::optional<Eigen::Vector2d> Renderer::toPixel(int panel, const Eigen::Vector3d& world) const {
  if (panel < 0 || static_cast<std::size_t>(panel) >= impl_->cache.size()) return std::nullopt;
  vtkRenderer* r = impl_->cache[static_cast<std::size_t>(panel)].renderer;
  r->SetWorldPoint(world.x(), world.y(), world.z(), 1);
  r->WorldToDisplay();
  const double* d = r->GetDisplayPoint();
  if (d[2] < 0 || d[2] > 1) return std::nullopt;
  return Eigen::Vector2d(d[0], impl_->height - d[1]);
}

Eigen::Vector3d Renderer::fromPixel(int panel, const Eigen::Vector2d& pixel,
                                    const Eigen::Vector3d& reference) const {
  if (panel < 0 || static_cast<std::size_t>(panel) >= impl_->cache.size()) return reference;
  vtkRenderer* r = impl_->cache[static_cast<std::size_t>(panel)].renderer;
  r->SetWorldPoint(reference.x(), reference.y(), reference.z(), 1);
  r->WorldToDisplay();
  const double depth = r->GetDisplayPoint()[2];
  r->SetDisplayPoint(pixel.x(), impl_->height - pixel.y(), depth);
  r->DisplayToWorld();
  const double* w = r->GetWorldPoint();
  if (std::abs(w[3]) < 1e-12) return reference;
  return Eigen::Vector3d(w[0] / w[3], w[1] / w[3], w[2] / w[3]);
}

int pickPoint(const Renderer& renderer, int panel, const SceneData& scene,
              const Eigen::Vector2d& pixel, double radius) {
  double best = radius * radius;
  int found = -1;
  for (std::size_t i = 0; i < scene.cloud.size(); ++i) {
    if (!scene.is_ground.empty() && scene.is_ground[i]) continue;
    const auto at = renderer.toPixel(panel, scene.cloud.points[i].cast<double>());
    if (!at) continue;
    const double d2 = (*at - pixel).squaredNorm();
    if (d2 < best) {
      best = d2;
      found = static_cast<int>(i);
    }
  }
  return found;
}

}  // namespace hmr::widgets

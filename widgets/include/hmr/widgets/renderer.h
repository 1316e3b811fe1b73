#pragma once
// Draws a SceneData (scene.h) through VTK into panels of one image: headless (a Mesa
// surfaceless EGL context, no X server) or into the caller's current OpenGL context (a GLFW
// window). VTK stays inside widgets/src; this header names none of it.
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "hmr/widgets/image.h"
#include "hmr/widgets/scene.h"

class vtkRenderWindow;

namespace hmr::widgets {

enum class ColourMode { kHeight, kIntensity, kRange, kSegment, kConfidence, kSolid };
// "height" | "intensity" | "range" | "segment" | "confidence" (per-point person confidence,
// SceneData::confidence; grey where unknown) | "solid" (one blue); hmr::InputError otherwise.
ColourMode colourModeFromName(const std::string& name);

enum class CameraPreset {
  kSceneBehind,  // the whole scene from behind and above the sensor
  kSceneTop,     // the whole scene from above
  kPersonFront,  // one person, auto-framed, looking at the body's front
  kPersonSide,   // the same, 90 degrees to its left
  kPersonTop,    // the same, from above
};

// Point sizes in screen pixels (a point is a square of that side at any distance), the one
// default of every front end: hmr render, hmr-view and the studio.
inline constexpr float kScenePointSize = 2;   // a whole frame
inline constexpr float kPersonPointSize = 4;  // one person's front, side and top views

struct LayerOptions {
  ColourMode colour = ColourMode::kHeight;
  float point_size = kScenePointSize;
  bool points = true;
  bool ground = true;  // draw ground points
  bool meshes = true;
  double mesh_opacity = 1;
  bool wireframe = false;
  bool edges = false;          // triangle edges over the surface
  bool mpere_colours = false;  // colour meshes by per-face error (with a colour bar)
  bool mpere_edges = false;    // draw every mesh edge coloured by its own relative error
  double mpere_max = 0.25;     // top of the colour scale
  bool skeletons = false;
  bool joint_names = false;
  bool boxes = true;
  bool labels = true;  // person ids beside boxes
  // Every field decides which actors a panel has: equal options reuse them (Renderer).
  bool operator==(const LayerOptions&) const = default;
};

// One viewport of the image, in normalised coordinates (0,0 bottom left).
struct Panel {
  double x0 = 0, y0 = 0, x1 = 1, y1 = 1;
  CameraPreset camera = CameraPreset::kSceneBehind;
  int person = -1;  // index into SceneData::persons for person cameras (only that person drawn)
  std::string caption;
  bool colour_bar = false;  // the MPERE colour bar (with layers.mpere_colours)
  LayerOptions layers;
  // The camera turned from its preset: about the vertical (degrees), raised (degrees), and
  // zoomed (> 1 closer). The studio's linked front and side views share one orbit.
  double orbit_deg = 0, elevation_deg = 0, zoom = 1;
  int highlight = -1;  // index into SceneData::persons drawn with a heavy box (the selection)
};

class Renderer {
 public:
  // Headless: a surfaceless EGL context of its own. Throws hmr::IoError when none can be made.
  Renderer(int width, int height);
  // Into the OpenGL context current on this thread (a GLFW window); the caller swaps buffers.
  struct CurrentContext {};
  Renderer(CurrentContext, int width, int height);
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  void resize(int width, int height);
  // Replaces what is drawn. With the same layout as the last call (panels, layers, which persons
  // have meshes) the actors and mappers are kept and only their data arrays refilled (playback).
  void setPanels(const SceneData& scene, const std::vector<Panel>& panels);
  void render();
  // Draws the last render again into the current context's window (framebuffer 0) without
  // rendering: for a GUI that redraws its panels over an unchanged scene.
  void present();
  Image capture();  // the last render, top row first
  // Lets `draw` put its own renderers into the window (a chart, chart.h); the next setPanels()
  // starts afresh.
  void drawWith(const std::function<void(vtkRenderWindow*)>& draw);

  // Picking and dragging, for the panels of the last setPanels() (pixels: x right, y down,
  // from the image's top left). The panel holding a pixel (-1: none); where a world point
  // lands in a panel (nullopt: behind the camera); the world point under a pixel on the plane
  // through `reference` parallel to the screen (a dragged joint moves in the view's plane).
  int panelAt(const Eigen::Vector2d& pixel) const;
  std::optional<Eigen::Vector2d> toPixel(int panel, const Eigen::Vector3d& world) const;
  Eigen::Vector3d fromPixel(int panel, const Eigen::Vector2d& pixel,
                            const Eigen::Vector3d& reference) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Picking: the non-ground point of `scene` nearest to `pixel` in `panel` of the renderer's last
// setPanels(), within `radius` pixels; -1 when none. (The studio and hmr-view select a person
// through its owner, scene.point_owner.)
int pickPoint(const Renderer& renderer, int panel, const SceneData& scene,
              const Eigen::Vector2d& pixel, double radius = 8);

// Panel layouts of `hmr render --view ...` (the light viewer uses the same ones).
std::vector<Panel> scenePanels(const SceneData& scene, const LayerOptions& layers);
std::vector<Panel> personPanels(const SceneData& scene, std::size_t person,
                                const LayerOptions& layers);  // front, side, top
std::vector<Panel> mperePanels(const SceneData& scene, std::size_t person,
                               const LayerOptions& layers);  // front, side, MPERE colours
// Columns of meshColumns(): front view above, side view below; `labels` captions per column.
std::vector<Panel> columnPanels(const SceneData& scene, const std::vector<std::string>& labels,
                                const LayerOptions& layers);
// Grid of persons (all reconstructed ones), each front + side with MPERE colours and metrics;
// columns x rows cells chosen for the image's aspect; `cols` and `rows` receive the grid.
std::vector<Panel> sheetPanels(const SceneData& scene, const LayerOptions& layers, int width,
                               int height, int* cols = nullptr, int* rows = nullptr);

}  // namespace hmr::widgets

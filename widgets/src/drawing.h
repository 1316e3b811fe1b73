#pragma once
// The renderer's drawing pieces (private to widgets/): colours (drawing_colours.cpp), VTK
// actors filled from the scene's data (drawing_actors.cpp) and cameras (drawing_cameras.cpp).
// renderer.cpp assembles them into panels; renderer_layouts.cpp lays the panels out.
#include <vtkActor.h>
#include <vtkLookupTable.h>
#include <vtkPolyData.h>
#include <vtkRenderer.h>
#include <vtkSmartPointer.h>
#include <vtkTextActor.h>

#include <array>
#include <string>
#include <utility>
#include <vector>

#include "hmr/widgets/renderer.h"

namespace hmr::widgets::draw {

using Rgb = std::array<double, 3>;

struct PointColouring {
  ColourMode mode;
  double lo = 0, hi = 1;
};

// A person's colour follows its id (not its row), so it keeps its colour across frames, edits
// and views.
Rgb personColour(int id);

// A perceptual ramp (viridis-like), t in [0, 1].
Rgb ramp(double t);

// Low and high percentiles of a value over the points (robust colour ranges).
std::pair<double, double> percentiles(std::vector<float> v, double lo, double hi);

PointColouring colouring(const SceneData& s, ColourMode mode);

Rgb pointColour(const SceneData& s, const PointColouring& c, std::size_t i);

// Fills (or refills, between frames) the points polydata of a panel.
void fillPoints(vtkPolyData* poly, const SceneData& s, const std::vector<int>* subset,
                const LayerOptions& layers);

vtkSmartPointer<vtkActor> pointsActor(vtkPolyData* poly, const LayerOptions& layers);

vtkSmartPointer<vtkLookupTable> errorTable(double max);

bool meshColoured(const SceneData& scene, const PersonLayer& p, const LayerOptions& layers);

// Fills (or refills) a mesh polydata: vertices with smooth normals, faces, per-face error when
// coloured. The body model's faces are consistently oriented, so its normals are the sums of the
// unit normals of the faces around each vertex (what vtkPolyDataNormals gives without
// splitting, at a fraction of its cost); faces of the mesh's own (read from a file) may wind
// either way, and vtkPolyDataNormals orders them.
void fillMesh(vtkPolyData* poly, const SceneData& scene, const PersonLayer& p, bool coloured);

vtkSmartPointer<vtkActor> meshActor(vtkPolyData* poly, bool coloured, const LayerOptions& layers);

void fillLines(vtkPolyData* poly, const std::vector<Eigen::Vector3d>& ends);

// A mesh's edges as lines with their relative errors as cell scalars.
void fillEdges(vtkPolyData* poly, const Points3& vertices, const EdgeErrors& e);

// Coloured dots (joints, keypoint markers).
void fillDots(vtkPolyData* poly, const std::vector<Eigen::Vector3d>& at,
              const std::vector<Rgb>& rgb);

vtkSmartPointer<vtkActor> linesActor(vtkPolyData* poly, const Rgb& colour, float width);

std::vector<Eigen::Vector3d> boxEdges(const Box3& box);

// A label anchored at a 3D point, drawn flat over the scene (a 2D actor: no translucent pass,
// which a 3D billboard's alpha would start at the cost of a full-window blend every frame).
vtkSmartPointer<vtkTextActor> label3d(const std::string& text, const Eigen::Vector3d& at,
                                      const Rgb& colour, int size);

// Turns a viewing direction about the vertical by `orbit_deg` and raises it by `elevation_deg`.
Eigen::Vector3d orbitDirection(const Eigen::Vector3d& dir, double orbit_deg, double elevation_deg);

// Camera for one person: looking along -dir at the person, framed on its mesh and points.
void framePerson(vtkRenderer* renderer, const SceneData& s, const PersonLayer& p,
                 const Panel& panel, double aspect);

void frameScene(vtkRenderer* renderer, const SceneData& s, const Panel& panel, double aspect);

}  // namespace hmr::widgets::draw

// The scene layer's VTK side: actors for points, meshes, skeletons, boxes and labels, camera
// presets, and the headless OpenGL context (Mesa surfaceless EGL; see README "Headless").
// clang-format off
#include <vtk_glew.h>  // before any other OpenGL header
// clang-format on
#include "hmr/widgets/renderer.h"

#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <fmt/format.h>
#include <optional>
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
namespace {

using Rgb = std::array<double, 3>;

constexpr std::array<Rgb, 8> kPersonColours = {{{0.90, 0.16, 0.16},
                                                {0.12, 0.55, 0.24},
                                                {0.16, 0.31, 0.86},
                                                {0.90, 0.55, 0.08},
                                                {0.59, 0.16, 0.71},
                                                {0.08, 0.67, 0.75},
                                                {0.80, 0.20, 0.55},
                                                {0.45, 0.35, 0.15}}};

// A person's colour follows its id (not its row), so it keeps its colour across frames, edits
// and views.
Rgb personColour(int id) {
  return kPersonColours[static_cast<std::size_t>(std::max(0, id)) % kPersonColours.size()];
}

// A perceptual ramp (viridis-like), t in [0, 1].
Rgb ramp(double t) {
  static constexpr std::array<Rgb, 5> stops = {{{0.27, 0.00, 0.33},
                                                {0.23, 0.32, 0.55},
                                                {0.13, 0.57, 0.55},
                                                {0.37, 0.79, 0.38},
                                                {0.99, 0.91, 0.14}}};
  t = std::clamp(t, 0.0, 1.0) * (stops.size() - 1);
  const auto i = std::min<std::size_t>(static_cast<std::size_t>(t), stops.size() - 2);
  const double f = t - i;
  return {stops[i][0] + f * (stops[i + 1][0] - stops[i][0]),
          stops[i][1] + f * (stops[i + 1][1] - stops[i][1]),
          stops[i][2] + f * (stops[i + 1][2] - stops[i][2])};
}

// Low and high percentiles of a value over the points (robust colour ranges).
std::pair<double, double> percentiles(std::vector<float> v, double lo, double hi) {
  if (v.empty()) return {0, 1};
  auto at = [&](double q) {
    const auto k = static_cast<std::size_t>(q * (v.size() - 1));
    std::nth_element(v.begin(), v.begin() + static_cast<long>(k), v.end());
    return static_cast<double>(v[k]);
  };
  const double a = at(lo), b = at(hi);
  return {a, b > a ? b : a + 1};
}

struct PointColouring {
  ColourMode mode;
  double lo = 0, hi = 1;
};

PointColouring colouring(const SceneData& s, ColourMode mode) {
  PointColouring c{mode};
  std::vector<float> v;
  v.reserve(s.cloud.size());
  if (mode == ColourMode::kHeight) {
    for (const auto& p : s.cloud.points) v.push_back(p.z());
    std::tie(c.lo, c.hi) = percentiles(std::move(v), 0.02, 0.995);
  } else if (mode == ColourMode::kIntensity) {
    v = s.cloud.intensity;
    std::tie(c.lo, c.hi) = percentiles(std::move(v), 0.0, 0.98);
  } else if (mode == ColourMode::kRange) {
    for (const auto& p : s.cloud.points) v.push_back((p.cast<double>() + s.cloud.origin).norm());
    std::tie(c.lo, c.hi) = percentiles(std::move(v), 0.0, 0.98);
  }
  return c;
}

Rgb pointColour(const SceneData& s, const PointColouring& c, std::size_t i) {
  const bool ground = !s.is_ground.empty() && s.is_ground[i];
  switch (c.mode) {
    case ColourMode::kHeight:
      return ramp((s.cloud.points[i].z() - c.lo) / (c.hi - c.lo));
    case ColourMode::kIntensity:
      return s.cloud.intensity.empty() ? Rgb{0.5, 0.5, 0.5}
                                       : ramp((s.cloud.intensity[i] - c.lo) / (c.hi - c.lo));
    case ColourMode::kRange:
      return ramp(((s.cloud.points[i].cast<double>() + s.cloud.origin).norm() - c.lo) /
                  (c.hi - c.lo));
    case ColourMode::kSolid:
      return {0.10, 0.50, 0.25};  // green: not a colour of the MPERE ramp (blue-white-red)
    case ColourMode::kConfidence: {
      const float conf = s.confidence.empty() ? -1.0f : s.confidence[i];
      if (conf < 0) return ground ? Rgb{0.85, 0.85, 0.85} : Rgb{0.6, 0.6, 0.6};
      return ramp(conf);
    }
    case ColourMode::kSegment:
      break;
  }
  const int owner = s.point_owner.empty() ? -1 : s.point_owner[i];
  if (owner >= 0) return personColour(s.persons[static_cast<std::size_t>(owner)].id);
  return ground ? Rgb{0.78, 0.78, 0.78} : Rgb{0.45, 0.45, 0.45};
}

// Fills (or refills, between frames) the points polydata of a panel.
void fillPoints(vtkPolyData* poly, const SceneData& s, const std::vector<int>* subset,
                const LayerOptions& layers) {
  const PointColouring c = colouring(s, layers.colour);
  vtkNew<vtkPoints> points;
  points->SetDataTypeToFloat();
  vtkNew<vtkUnsignedCharArray> colours;
  colours->SetNumberOfComponents(3);
  vtkNew<vtkCellArray> verts;
  const std::size_t n = subset ? subset->size() : s.cloud.size();
  points->SetNumberOfPoints(static_cast<vtkIdType>(n));
  colours->SetNumberOfTuples(static_cast<vtkIdType>(n));
  auto* xyz = static_cast<float*>(points->GetVoidPointer(0));
  unsigned char* u = colours->GetPointer(0);
  vtkIdType id = 0;
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t i = subset ? static_cast<std::size_t>((*subset)[k]) : k;
    if (!layers.ground && !s.is_ground.empty() && s.is_ground[i]) continue;
    const auto& p = s.cloud.points[i];
    xyz[3 * id] = p.x();
    xyz[3 * id + 1] = p.y();
    xyz[3 * id + 2] = p.z();
    const Rgb rgb = pointColour(s, c, i);
    u[3 * id] = static_cast<unsigned char>(255 * rgb[0]);
    u[3 * id + 1] = static_cast<unsigned char>(255 * rgb[1]);
    u[3 * id + 2] = static_cast<unsigned char>(255 * rgb[2]);
    ++id;
  }
  points->SetNumberOfPoints(id);
  colours->SetNumberOfTuples(id);
  verts->AllocateExact(1, id);
  verts->InsertNextCell(id);
  for (vtkIdType i = 0; i < id; ++i) verts->InsertCellPoint(i);
  poly->SetPoints(points);
  poly->SetVerts(verts);
  poly->GetPointData()->SetScalars(colours);
}

vtkSmartPointer<vtkActor> pointsActor(vtkPolyData* poly, const LayerOptions& layers) {
  vtkNew<vtkPolyDataMapper> mapper;
  mapper->SetInputData(poly);
  auto actor = vtkSmartPointer<vtkActor>::New();
  actor->SetMapper(mapper);
  actor->GetProperty()->SetPointSize(layers.point_size);
  actor->GetProperty()->LightingOff();  // points have no normals: flat colours
  return actor;
}

vtkSmartPointer<vtkLookupTable> errorTable(double max) {
  auto table = vtkSmartPointer<vtkLookupTable>::New();
  table->SetNumberOfTableValues(64);
  table->SetRange(0, max);
  for (int i = 0; i < 64; ++i) {  // blue (no error) -> white -> red (distorted)
    const double t = i / 63.0;
    const double r = t < 0.5 ? 0.2 + 1.6 * t : 1.0;
    const double g = t < 0.5 ? 0.4 + 1.2 * t : 1.0 - 1.6 * (t - 0.5);
    const double b = t < 0.5 ? 1.0 : 1.0 - 1.8 * (t - 0.5);
    table->SetTableValue(i, r, std::max(0.0, g), std::max(0.0, b));
  }
  table->SetNanColor(0.6, 0.6, 0.6, 1);
  table->Build();
  return table;
}

bool meshColoured(const SceneData& scene, const PersonLayer& p, const LayerOptions& layers) {
  const Faces3& faces = p.faces.rows() > 0 ? p.faces : scene.faces;
  return layers.mpere_colours && p.face_error.size() == static_cast<std::size_t>(faces.rows());
}

// Fills (or refills) a mesh polydata: vertices with smooth normals, faces, per-face error when
// coloured. The body model's faces are consistently oriented, so its normals are the sums of the
// unit normals of the faces around each vertex (what vtkPolyDataNormals gives without
// splitting, at a fraction of its cost); faces of the mesh's own (read from a file) may wind
// either way, and vtkPolyDataNormals orders them.
void fillMesh(vtkPolyData* poly, const SceneData& scene, const PersonLayer& p, bool coloured) {
  const Faces3& faces = p.faces.rows() > 0 ? p.faces : scene.faces;
  vtkNew<vtkPoints> points;
  points->SetNumberOfPoints(p.vertices.rows());
  for (Eigen::Index i = 0; i < p.vertices.rows(); ++i)
    points->SetPoint(i, p.vertices(i, 0), p.vertices(i, 1), p.vertices(i, 2));
  poly->SetPoints(points);
  // The body model's faces are the same every frame: a refill keeps them.
  if (p.faces.rows() > 0 || poly->GetNumberOfPolys() != faces.rows()) {
    vtkNew<vtkCellArray> cells;
    cells->AllocateExact(faces.rows(), 3 * faces.rows());
    for (Eigen::Index f = 0; f < faces.rows(); ++f) {
      const vtkIdType ids[3] = {faces(f, 0), faces(f, 1), faces(f, 2)};
      cells->InsertNextCell(3, ids);
    }
    poly->SetPolys(cells);
  }
  if (p.faces.rows() > 0) {
    vtkNew<vtkPolyData> input;
    input->SetPoints(points);
    input->SetPolys(poly->GetPolys());
    vtkNew<vtkPolyDataNormals> oriented;
    oriented->SetInputData(input);
    oriented->SplittingOff();
    oriented->Update();
    poly->SetPolys(oriented->GetOutput()->GetPolys());
    poly->GetPointData()->SetNormals(oriented->GetOutput()->GetPointData()->GetNormals());
  } else {
    Points3 sum = Points3::Zero(p.vertices.rows(), 3);
    for (Eigen::Index f = 0; f < faces.rows(); ++f) {
      const Eigen::Vector3d a = p.vertices.row(faces(f, 0)), b = p.vertices.row(faces(f, 1)),
                            c = p.vertices.row(faces(f, 2));
      const Eigen::Vector3d n = (b - a).cross(c - a).normalized();  // zero for a degenerate face
      for (int k = 0; k < 3; ++k) sum.row(faces(f, k)) += n.transpose();
    }
    vtkNew<vtkFloatArray> normals;
    normals->SetNumberOfComponents(3);
    normals->SetNumberOfTuples(p.vertices.rows());
    for (Eigen::Index i = 0; i < p.vertices.rows(); ++i) {
      const Eigen::Vector3d n = sum.row(i).normalized();
      normals->SetTuple3(i, n.x(), n.y(), n.z());
    }
    poly->GetPointData()->SetNormals(normals);
  }
  if (coloured) {
    vtkNew<vtkDoubleArray> error;
    error->SetNumberOfValues(static_cast<vtkIdType>(p.face_error.size()));
    for (std::size_t f = 0; f < p.face_error.size(); ++f)
      error->SetValue(static_cast<vtkIdType>(f), p.face_error[f]);
    poly->GetCellData()->SetScalars(error);
  }
}

vtkSmartPointer<vtkActor> meshActor(vtkPolyData* poly, bool coloured, const LayerOptions& layers) {
  vtkNew<vtkPolyDataMapper> mapper;
  mapper->SetInputData(poly);
  auto actor = vtkSmartPointer<vtkActor>::New();
  if (coloured) {
    mapper->SetLookupTable(errorTable(layers.mpere_max));
    mapper->SetScalarModeToUseCellData();
    mapper->UseLookupTableScalarRangeOn();
    mapper->ScalarVisibilityOn();
  } else {
    mapper->ScalarVisibilityOff();
    actor->GetProperty()->SetColor(0.85, 0.72, 0.62);
  }
  actor->SetMapper(mapper);
  actor->GetProperty()->SetOpacity(layers.mesh_opacity);
  if (layers.wireframe) actor->GetProperty()->SetRepresentationToWireframe();
  if (layers.edges) {
    actor->GetProperty()->EdgeVisibilityOn();
    actor->GetProperty()->SetEdgeColor(0.35, 0.25, 0.2);
  }
  return actor;
}

void fillLines(vtkPolyData* poly, const std::vector<Eigen::Vector3d>& ends) {
  vtkNew<vtkPoints> points;
  vtkNew<vtkCellArray> lines;
  for (std::size_t i = 0; i + 1 < ends.size(); i += 2) {
    const vtkIdType a = points->InsertNextPoint(ends[i].data());
    const vtkIdType b = points->InsertNextPoint(ends[i + 1].data());
    const vtkIdType ids[2] = {a, b};
    lines->InsertNextCell(2, ids);
  }
  poly->SetPoints(points);
  poly->SetLines(lines);
}

// A mesh's edges as lines with their relative errors as cell scalars.
void fillEdges(vtkPolyData* poly, const Points3& vertices, const EdgeErrors& e) {
  vtkNew<vtkPoints> points;
  points->SetNumberOfPoints(vertices.rows());
  for (Eigen::Index i = 0; i < vertices.rows(); ++i)
    points->SetPoint(i, vertices(i, 0), vertices(i, 1), vertices(i, 2));
  vtkNew<vtkCellArray> lines;
  lines->AllocateExact(static_cast<vtkIdType>(e.edges.size()), 2 * static_cast<vtkIdType>(e.edges.size()));
  vtkNew<vtkDoubleArray> error;
  error->SetNumberOfValues(static_cast<vtkIdType>(e.edges.size()));
  for (std::size_t k = 0; k < e.edges.size(); ++k) {
    const vtkIdType ids[2] = {e.edges[k][0], e.edges[k][1]};
    lines->InsertNextCell(2, ids);
    error->SetValue(static_cast<vtkIdType>(k), e.error[k]);
  }
  poly->SetPoints(points);
  poly->SetLines(lines);
  poly->GetCellData()->SetScalars(error);
}

// Coloured dots (joints, keypoint markers).
void fillDots(vtkPolyData* poly, const std::vector<Eigen::Vector3d>& at, const std::vector<Rgb>& rgb) {
  vtkNew<vtkPoints> points;
  vtkNew<vtkCellArray> verts;
  vtkNew<vtkUnsignedCharArray> colours;
  colours->SetNumberOfComponents(3);
  for (std::size_t i = 0; i < at.size(); ++i) {
    const vtkIdType id = points->InsertNextPoint(at[i].data());
    verts->InsertNextCell(1, &id);
    const unsigned char c[3] = {static_cast<unsigned char>(255 * rgb[i][0]),
                                static_cast<unsigned char>(255 * rgb[i][1]),
                                static_cast<unsigned char>(255 * rgb[i][2])};
    colours->InsertNextTypedTuple(c);
  }
  poly->SetPoints(points);
  poly->SetVerts(verts);
  poly->GetPointData()->SetScalars(colours);
}

vtkSmartPointer<vtkActor> linesActor(vtkPolyData* poly, const Rgb& colour, float width) {
  vtkNew<vtkPolyDataMapper> mapper;
  mapper->SetInputData(poly);
  auto actor = vtkSmartPointer<vtkActor>::New();
  actor->SetMapper(mapper);
  actor->GetProperty()->SetColor(colour[0], colour[1], colour[2]);
  actor->GetProperty()->SetLineWidth(width);
  actor->GetProperty()->LightingOff();
  return actor;
}

std::vector<Eigen::Vector3d> boxEdges(const Box3& box) {
  const double c = std::cos(box.yaw), s = std::sin(box.yaw);
  auto corner = [&](int i) {
    const double x = ((i & 1) ? 0.5 : -0.5) * box.size.x();
    const double y = ((i & 2) ? 0.5 : -0.5) * box.size.y();
    const double z = ((i & 4) ? 0.5 : -0.5) * box.size.z();
    return Eigen::Vector3d(box.center.x() + c * x - s * y, box.center.y() + s * x + c * y,
                           box.center.z() + z);
  };
  std::vector<Eigen::Vector3d> ends;
  for (int i = 0; i < 8; ++i) {
    for (int bit : {1, 2, 4}) {
      if (!(i & bit)) {
        ends.push_back(corner(i));
        ends.push_back(corner(i | bit));
      }
    }
  }
  return ends;
}

// A label anchored at a 3D point, drawn flat over the scene (a 2D actor: no translucent pass,
// which a 3D billboard's alpha would start at the cost of a full-window blend every frame).
vtkSmartPointer<vtkTextActor> label3d(const std::string& text, const Eigen::Vector3d& at,
                                      const Rgb& colour, int size) {
  auto label = vtkSmartPointer<vtkTextActor>::New();
  label->SetInput(text.c_str());
  label->GetPositionCoordinate()->SetCoordinateSystemToWorld();
  label->GetPositionCoordinate()->SetValue(at.x(), at.y(), at.z());
  label->GetTextProperty()->SetColor(colour[0], colour[1], colour[2]);
  label->GetTextProperty()->SetFontSize(size);
  label->GetTextProperty()->BoldOn();
  label->GetTextProperty()->SetJustificationToCentered();
  return label;
}

// Turns a viewing direction about the vertical by `orbit_deg` and raises it by `elevation_deg`.
Eigen::Vector3d orbitDirection(const Eigen::Vector3d& dir, double orbit_deg, double elevation_deg) {
  const double a = orbit_deg * M_PI / 180, e = std::clamp(elevation_deg, -85.0, 85.0) * M_PI / 180;
  Eigen::Vector3d h(std::cos(a) * dir.x() - std::sin(a) * dir.y(),
                    std::sin(a) * dir.x() + std::cos(a) * dir.y(), 0);
  const double r = h.norm();
  if (r < 1e-9) return dir;
  const double z0 = std::atan2(dir.z(), r) + e;
  h /= r;
  return (std::cos(z0) * h + std::sin(z0) * Eigen::Vector3d::UnitZ()).normalized();
}

// Camera for one person: looking along -dir at the person, framed on its mesh and points.
void framePerson(vtkRenderer* renderer, const SceneData& s, const PersonLayer& p,
                 const Panel& panel, double aspect) {
  const CameraPreset preset = panel.camera;
  Eigen::Vector3d centre = p.box.center;
  std::vector<Eigen::Vector3d> pts;
  const Eigen::Index step = std::max<Eigen::Index>(1, p.vertices.rows() / 1000);
  for (Eigen::Index i = 0; i < p.vertices.rows(); i += step) pts.push_back(p.vertices.row(i));
  for (int i : p.points) pts.push_back(s.cloud.points[static_cast<std::size_t>(i)].cast<double>());
  if (pts.empty()) pts.push_back(centre);
  Eigen::Vector3d lo = pts.front(), hi = pts.front();
  for (const auto& q : pts) {
    lo = lo.cwiseMin(q);
    hi = hi.cwiseMax(q);
  }
  centre = 0.5 * (lo + hi);
  const Eigen::Vector3d front = p.facing;
  const Eigen::Vector3d left(-front.y(), front.x(), 0);
  Eigen::Vector3d dir = front, up = Eigen::Vector3d::UnitZ();
  if (preset == CameraPreset::kPersonSide) dir = left;
  if (preset == CameraPreset::kPersonTop) {
    dir = Eigen::Vector3d::UnitZ();
    up = orbitDirection(front, panel.orbit_deg, 0);
  } else {
    dir = orbitDirection(dir, panel.orbit_deg, panel.elevation_deg);
    up = (Eigen::Vector3d::UnitZ() - dir.z() * dir).normalized();
  }
  const Eigen::Vector3d right = up.cross(dir).normalized();
  double half_w = 0, half_h = 0;
  for (const auto& q : pts) {
    half_w = std::max(half_w, std::abs((q - centre).dot(right)));
    half_h = std::max(half_h, std::abs((q - centre).dot(up)));
  }
  vtkCamera* camera = renderer->GetActiveCamera();
  camera->ParallelProjectionOn();
  // Room for the caption above the head: the body sits a little low in the panel.
  const double scale = 1.15 * std::max({half_h, half_w / aspect, 0.3}) / std::max(0.05, panel.zoom);
  if (preset != CameraPreset::kPersonTop) centre += 0.1 * scale * up;
  camera->SetFocalPoint(centre.data());
  const Eigen::Vector3d eye = centre + 10 * dir;
  camera->SetPosition(eye.data());
  camera->SetViewUp(up.data());
  camera->SetParallelScale(scale);
  camera->SetClippingRange(1, 20);
}

void frameScene(vtkRenderer* renderer, const SceneData& s, const Panel& panel, double aspect) {
  const CameraPreset preset = panel.camera;
  const double zoom = std::max(0.05, panel.zoom);
  // Around the people (or 15 m ahead when there are none), within 40 m.
  Eigen::Vector3d lo(0, -8, -2), hi(20, 8, 0);
  if (!s.persons.empty()) {
    lo = hi = s.persons.front().box.center;
    for (const auto& p : s.persons) {
      lo = lo.cwiseMin(p.box.center);
      hi = hi.cwiseMax(p.box.center);
    }
    lo.x() = std::min(lo.x(), 0.0);
  }
  lo -= Eigen::Vector3d(3, 3, 0);
  hi += Eigen::Vector3d(3, 3, 0);
  const Eigen::Vector3d centre = 0.5 * (lo + hi);
  vtkCamera* camera = renderer->GetActiveCamera();
  if (preset == CameraPreset::kSceneTop) {
    camera->ParallelProjectionOn();
    camera->SetFocalPoint(centre.x(), centre.y(), 0);
    camera->SetPosition(centre.x(), centre.y(), 100);
    const Eigen::Vector3d up = orbitDirection(Eigen::Vector3d::UnitX(), panel.orbit_deg, 0);
    camera->SetViewUp(up.data());
    const double half_x = 0.5 * (hi.x() - lo.x()), half_y = 0.5 * (hi.y() - lo.y());
    camera->SetParallelScale(std::max(half_x, half_y / aspect) / zoom);
    camera->SetClippingRange(50, 150);
    return;
  }
  // From behind and above the sensor, looking at the people.
  camera->ParallelProjectionOff();
  const double span = std::max(hi.x() - lo.x(), (hi.y() - lo.y()) / aspect);
  camera->SetViewAngle(45);
  const Eigen::Vector3d focal(centre.x(), centre.y(), centre.z() - 0.5);
  const Eigen::Vector3d offset = Eigen::Vector3d(lo.x() - 0.55 * span, centre.y(), 0.45 * span + 2) - focal;
  const Eigen::Vector3d eye =
      focal + offset.norm() / zoom * orbitDirection(offset.normalized(), panel.orbit_deg, panel.elevation_deg);
  camera->SetFocalPoint(focal.data());
  camera->SetPosition(eye.data());
  camera->SetViewUp(0, 0, 1);
  renderer->ResetCameraClippingRange();
}

}  // namespace

ColourMode colourModeFromName(const std::string& name) {
  if (name == "height") return ColourMode::kHeight;
  if (name == "intensity") return ColourMode::kIntensity;
  if (name == "range") return ColourMode::kRange;
  if (name == "segment") return ColourMode::kSegment;
  if (name == "confidence") return ColourMode::kConfidence;
  if (name == "solid") return ColourMode::kSolid;
  throw InputError("--colour '" + name + "': expected height, intensity, range, segment, confidence or solid");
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
    l.persons.push_back({p.markers.size(), !p.edge_error.edges.empty(), p.reconstructed, p.vertices.rows() > 0,
                         p.face_error.size() == static_cast<std::size_t>(faces.rows())});
  }
  for (const Panel& q : panels)
    l.panels.push_back({q.x0, q.y0, q.x1, q.y1, q.camera, q.person, q.highlight, !q.caption.empty(), q.colour_bar,
                        q.layers});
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
      Slot& slot = next([&](vtkPolyData* poly) -> vtkSmartPointer<vtkProp> {
        return pointsActor(poly, layers);
      });
      fillPoints(slot.poly, s, one ? &s.persons[static_cast<std::size_t>(panel.person)].points : nullptr,
                 layers);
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
          return linesActor(poly, personColour(p.id), static_cast<int>(k) == panel.highlight ? 5 : 2);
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

int pickPoint(const Renderer& renderer, int panel, const SceneData& scene, const Eigen::Vector2d& pixel,
              double radius) {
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

// ---- Layouts ----

std::vector<Panel> scenePanels(const SceneData&, const LayerOptions& layers) {
  Panel p;
  p.camera = CameraPreset::kSceneBehind;
  p.layers = layers;
  return {p};
}

std::vector<Panel> personPanels(const SceneData& s, std::size_t person,
                                const LayerOptions& layers) {
  std::vector<Panel> panels;
  const CameraPreset cams[3] = {CameraPreset::kPersonFront, CameraPreset::kPersonSide,
                                CameraPreset::kPersonTop};
  const char* names[3] = {"front", "side", "top"};
  for (int i = 0; i < 3; ++i) {
    Panel p;
    p.x0 = i / 3.0;
    p.x1 = (i + 1) / 3.0;
    p.camera = cams[i];
    p.person = static_cast<int>(person);
    p.layers = layers;
    p.layers.skeletons = true;
    p.layers.mesh_opacity = std::min(layers.mesh_opacity, 0.55);
    p.layers.joint_names = i == 0;
    p.caption = i == 0 ? metricsText(s.persons[person]) + "\n" + names[i] : names[i];
    panels.push_back(p);
  }
  return panels;
}

std::vector<Panel> mperePanels(const SceneData& s, std::size_t person, const LayerOptions& layers) {
  std::vector<Panel> panels;
  for (int i = 0; i < 2; ++i) {
    Panel p;
    p.x0 = i / 2.0;
    p.x1 = (i + 1) / 2.0;
    p.camera = i == 0 ? CameraPreset::kPersonFront : CameraPreset::kPersonSide;
    p.person = static_cast<int>(person);
    p.layers = layers;
    p.layers.mpere_colours = !layers.mpere_edges;  // edges coloured: the faces stay plain
    p.colour_bar = i == 1;
    const PersonLayer& pl = s.persons[person];
    p.caption = i == 0 ? metricsText(pl) + "\nfront"
                       : std::string(pl.face_error_from_truth ? "side; edges vs ground truth"
                                                              : "side; edges vs rest pose");
    panels.push_back(p);
  }
  return panels;
}

std::vector<Panel> columnPanels(const SceneData& s, const std::vector<std::string>& labels,
                                const LayerOptions& layers) {
  std::vector<Panel> panels;
  const double n = static_cast<double>(s.persons.size());
  for (std::size_t c = 0; c < s.persons.size(); ++c) {
    for (int row = 0; row < 2; ++row) {
      Panel p;
      p.x0 = c / n;
      p.x1 = (c + 1) / n;
      p.y0 = row == 0 ? 0.5 : 0.0;
      p.y1 = row == 0 ? 1.0 : 0.5;
      p.camera = row == 0 ? CameraPreset::kPersonFront : CameraPreset::kPersonSide;
      p.person = static_cast<int>(c);
      p.layers = layers;
      if (s.persons[c].points.size() > 0 && s.persons[c].reconstructed)
        p.layers.mesh_opacity = std::min(layers.mesh_opacity, 0.45);
      if (row == 0 && c < labels.size()) p.caption = labels[c];
      panels.push_back(p);
    }
  }
  return panels;
}

std::vector<Panel> sheetPanels(const SceneData& s, const LayerOptions& layers, int width,
                               int height, int* cols_out, int* rows_out) {
  std::vector<std::size_t> persons;
  for (std::size_t k = 0; k < s.persons.size(); ++k)
    if (s.persons[k].reconstructed) persons.push_back(k);
  const int n = static_cast<int>(persons.size());
  // Cells hold two views side by side (about 1:1 each, so a cell is 2:1): pick the grid whose
  // cells come closest to that shape.
  int best_cols = 1;
  double best = 1e9;
  for (int cols = 1; cols <= std::max(1, n); ++cols) {
    const int rows = (n + cols - 1) / std::max(1, cols);
    const double cell_aspect =
        (static_cast<double>(width) / cols) / (static_cast<double>(height) / std::max(1, rows));
    const double score = std::abs(std::log(cell_aspect / 1.6));
    if (score < best) {
      best = score;
      best_cols = cols;
    }
  }
  const int cols = best_cols, rows = std::max(1, (n + cols - 1) / cols);
  if (cols_out) *cols_out = cols;
  if (rows_out) *rows_out = rows;
  std::vector<Panel> panels;
  for (int c = 0; c < n; ++c) {
    const int col = c % cols, row = c / cols;
    const double x0 = static_cast<double>(col) / cols, x1 = static_cast<double>(col + 1) / cols;
    const double y1 = 1 - static_cast<double>(row) / rows,
                 y0 = 1 - static_cast<double>(row + 1) / rows;
    for (int i = 0; i < 2; ++i) {
      Panel p;
      p.x0 = x0 + (x1 - x0) * i / 2;
      p.x1 = x0 + (x1 - x0) * (i + 1) / 2;
      p.y0 = y0;
      p.y1 = y1;
      p.camera = i == 0 ? CameraPreset::kPersonFront : CameraPreset::kPersonSide;
      p.person = static_cast<int>(persons[static_cast<std::size_t>(c)]);
      p.layers = layers;
      p.layers.mpere_colours = !layers.mpere_edges;  // edges coloured: the faces stay plain
      p.colour_bar = i == 1 && c == n - 1;
      p.caption = i == 0 ? metricsText(s.persons[persons[static_cast<std::size_t>(c)]]) : "";
      panels.push_back(p);
    }
  }
  return panels;
}

}  // namespace hmr::widgets

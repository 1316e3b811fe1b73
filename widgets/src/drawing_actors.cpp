// VTK actors filled from the scene layer's data: points, meshes, lines, edges, dots, boxes, labels.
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
#include <cmath>

#include "drawing.h"
#include "hmr/core/error.h"

namespace hmr::widgets::draw {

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
  lines->AllocateExact(static_cast<vtkIdType>(e.edges.size()),
                       2 * static_cast<vtkIdType>(e.edges.size()));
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
void fillDots(vtkPolyData* poly, const std::vector<Eigen::Vector3d>& at,
              const std::vector<Rgb>& rgb) {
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

}  // namespace hmr::widgets::draw

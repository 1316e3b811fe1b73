// hmr-render-mesh: renders OBJ/PLY meshes to a PNG (front and side views side by side), for
// screenshots and visual checks. Needs an X display (run under xvfb-run when headless).
#include <vtkActor.h>
#include <vtkCamera.h>
#include <vtkCellArray.h>
#include <vtkNew.h>
#include <vtkPNGWriter.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyDataMapper.h>
#include <vtkPolyDataNormals.h>
#include <vtkProperty.h>
#include <vtkRenderWindow.h>
#include <vtkRenderer.h>
#include <vtkTextActor.h>
#include <vtkTextProperty.h>
#include <vtkUnsignedCharArray.h>
#include <vtkVertexGlyphFilter.h>
#include <vtkWindowToImageFilter.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <filesystem>
#include <sstream>

#include "hmr/core/error.h"
#include "hmr/io/mesh_io.h"
#include "hmr/io/point_cloud.h"

namespace {

vtkNew<vtkPolyData> toPolyData(const hmr::TriangleMesh& mesh) {
  vtkNew<vtkPoints> points;
  for (Eigen::Index i = 0; i < mesh.vertices.rows(); ++i) {
    points->InsertNextPoint(mesh.vertices(i, 0), mesh.vertices(i, 1), mesh.vertices(i, 2));
  }
  vtkNew<vtkCellArray> cells;
  for (Eigen::Index f = 0; f < mesh.faces.rows(); ++f) {
    const vtkIdType ids[3] = {mesh.faces(f, 0), mesh.faces(f, 1), mesh.faces(f, 2)};
    cells->InsertNextCell(3, ids);
  }
  vtkNew<vtkPolyData> poly;
  poly->SetPoints(points);
  poly->SetPolys(cells);
  return poly;
}

// A PCD as points coloured by label: grey background, one colour per labelled object.
vtkNew<vtkPolyData> pcdPolyData(const std::string& file) {
  const hmr::PointCloud cloud = hmr::readPcd(file);
  vtkNew<vtkPoints> points;
  vtkNew<vtkUnsignedCharArray> colours;
  colours->SetNumberOfComponents(3);
  colours->SetName("colours");
  const unsigned char palette[6][3] = {{220, 40, 40},  {30, 140, 60},  {40, 80, 220},
                                       {230, 140, 20}, {150, 40, 180}, {20, 170, 190}};
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    points->InsertNextPoint(cloud.points[i].x(), cloud.points[i].y(), cloud.points[i].z());
    const std::uint32_t label = cloud.label.empty() ? 0 : cloud.label[i];
    const unsigned char grey[3] = {150, 150, 150};
    colours->InsertNextTypedTuple(label == 0 ? grey : palette[(label - 1) % 6]);
  }
  vtkNew<vtkPolyData> poly;
  poly->SetPoints(points);
  poly->GetPointData()->SetScalars(colours);
  return poly;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Render meshes to a PNG: one column per mesh, front view above, side view below"};
  std::vector<std::string> inputs;
  std::string out, title;
  bool edges = false, zup = false, top = false;
  int size = 420;
  double zoom = 1.1;
  app.add_option("meshes", inputs,
                 "OBJ/PLY meshes or PCD clouds, one column each; A+B draws A and B in one column "
                 "(points over a mesh)")
      ->required();
  app.add_option("--out", out, "Output PNG")->required();
  app.add_option("--title", title, "Caption");
  app.add_option("--size", size, "Pixels per view")->capture_default_str();
  app.add_flag("--edges", edges, "Draw triangle edges");
  app.add_option("--zoom", zoom, "Camera zoom after fitting everything in view")
      ->capture_default_str();
  app.add_flag("--top", top,
               "Scenes (z up): a top view and an oblique view from behind the sensor");
  app.add_flag("--zup", zup,
               "Sensor-frame data (z up): view along the sensor's line of sight and from the side");
  CLI11_PARSE(app, argc, argv);
  try {
    vtkNew<vtkRenderWindow> window;
    window->SetOffScreenRendering(1);
    const int cols = static_cast<int>(inputs.size());
    window->SetSize(size * cols, 2 * size);
    for (int c = 0; c < cols; ++c) {
      std::vector<std::string> group;
      const std::string& arg = inputs[static_cast<std::size_t>(c)];
      std::stringstream spec(arg);
      if (std::filesystem::exists(arg)) {
        group.push_back(arg);
      } else {
        for (std::string part; std::getline(spec, part, '+');) group.push_back(part);
      }
      const bool overlay = group.size() > 1;
      for (int row = 0; row < 2; ++row) {
        vtkNew<vtkRenderer> renderer;
        for (const std::string& file : group) {
          vtkNew<vtkPolyDataMapper> mapper;
          vtkNew<vtkActor> actor;
          if (file.size() > 4 && file.substr(file.size() - 4) == ".pcd") {
            vtkNew<vtkVertexGlyphFilter> glyphs;
            glyphs->SetInputData(pcdPolyData(file));
            mapper->SetInputConnection(glyphs->GetOutputPort());
            actor->GetProperty()->SetPointSize(2);
            actor->SetMapper(mapper);
            renderer->AddActor(actor);
            continue;
          }
          const hmr::TriangleMesh mesh = hmr::readMesh(file);
          vtkNew<vtkPolyData> poly = toPolyData(mesh);
          if (mesh.faces.rows() == 0) {  // a point cloud
            vtkNew<vtkVertexGlyphFilter> glyphs;
            glyphs->SetInputData(poly);
            mapper->SetInputConnection(glyphs->GetOutputPort());
            actor->GetProperty()->SetColor(0.1, 0.25, 0.8);
            actor->GetProperty()->SetPointSize(4);
          } else {
            vtkNew<vtkPolyDataNormals> normals;
            normals->SetInputData(poly);
            normals->SetFeatureAngle(60);
            mapper->SetInputConnection(normals->GetOutputPort());
            actor->GetProperty()->SetColor(0.85, 0.72, 0.62);
            if (overlay) actor->GetProperty()->SetOpacity(0.45);
          }
          actor->SetMapper(mapper);
          if (edges) {
            actor->GetProperty()->EdgeVisibilityOn();
            actor->GetProperty()->SetEdgeColor(0.35, 0.25, 0.2);
          }
          renderer->AddActor(actor);
        }
        renderer->SetViewport(static_cast<double>(c) / cols, row == 0 ? 0.5 : 0.0,
                              static_cast<double>(c + 1) / cols, row == 0 ? 1.0 : 0.5);
        renderer->SetBackground(1, 1, 1);
        vtkCamera* camera = renderer->GetActiveCamera();
        if (top) {  // sensor frame seen from above (top row) and obliquely from behind (bottom row)
          camera->SetViewUp(row == 0 ? 1 : 0, 0, row == 0 ? 0 : 1);
          camera->SetFocalPoint(0, 0, 0);
          camera->SetPosition(row == 0 ? 0 : -1, 0, row == 0 ? 1 : 0.5);
        } else if (zup) {  // sensor frame: z up; "front" looks from the sensor, "side" from the
                           // left
          camera->SetViewUp(0, 0, 1);
          camera->SetFocalPoint(0, 0, 0);
          camera->SetPosition(row == 0 ? -1 : 0, row == 0 ? 0 : 1, 0);
        } else {  // model frame: y up, z forward (the body faces +z), x to the body's left
          camera->SetViewUp(0, 1, 0);
          camera->SetFocalPoint(0, 0, 0);
          camera->SetPosition(row == 0 ? 0 : -1, 0, row == 0 ? 1 : 0);
        }
        camera->ParallelProjectionOn();
        renderer->ResetCamera();
        camera->Zoom(zoom);
        if (row == 0) {
          vtkNew<vtkTextActor> label;
          std::string name = group.front();
          name = name.substr(name.find_last_of('/') + 1);
          label->SetInput(
              (c == 0 && !title.empty() ? title + "\n" : std::string()).append(name).c_str());
          label->GetTextProperty()->SetColor(0.1, 0.1, 0.1);
          label->GetTextProperty()->SetFontSize(14);
          label->SetPosition(6, 6);
          renderer->AddActor2D(label);
        }
        window->AddRenderer(renderer);
      }
    }
    window->Render();
    vtkNew<vtkWindowToImageFilter> grab;
    grab->SetInput(window);
    grab->Update();
    vtkNew<vtkPNGWriter> writer;
    writer->SetFileName(out.c_str());
    writer->SetInputConnection(grab->GetOutputPort());
    writer->Write();
  } catch (const hmr::Error& e) {
    std::fprintf(stderr, "hmr-render-mesh: error: %s\n", e.what());
    return 1;
  }
  return 0;
}

// hmr-render-mesh: renders OBJ/PLY meshes to a PNG (front and side views side by side), for
// screenshots and visual checks. Needs an X display (run under xvfb-run when headless).
#include <vtkActor.h>
#include <vtkCamera.h>
#include <vtkCellArray.h>
#include <vtkNew.h>
#include <vtkPNGWriter.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyDataMapper.h>
#include <vtkPolyDataNormals.h>
#include <vtkProperty.h>
#include <vtkRenderWindow.h>
#include <vtkRenderer.h>
#include <vtkTextActor.h>
#include <vtkTextProperty.h>
#include <vtkVertexGlyphFilter.h>
#include <vtkWindowToImageFilter.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <sstream>

#include "hmr/core/error.h"
#include "hmr/io/mesh_io.h"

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

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Render meshes to a PNG: one column per mesh, front view above, side view below"};
  std::vector<std::string> inputs;
  std::string out, title;
  bool edges = false, zup = false;
  int size = 420;
  app.add_option("meshes", inputs, "OBJ or PLY meshes, one column each; A+B draws A and B in one column (points over a mesh)")->required();
  app.add_option("--out", out, "Output PNG")->required();
  app.add_option("--title", title, "Caption");
  app.add_option("--size", size, "Pixels per view")->capture_default_str();
  app.add_flag("--edges", edges, "Draw triangle edges");
  app.add_flag("--zup", zup, "Sensor-frame data (z up): view along the sensor's line of sight and from the side");
  CLI11_PARSE(app, argc, argv);
  try {
    vtkNew<vtkRenderWindow> window;
    window->SetOffScreenRendering(1);
    const int cols = static_cast<int>(inputs.size());
    window->SetSize(size * cols, 2 * size);
    for (int c = 0; c < cols; ++c) {
      std::vector<std::string> group;
      std::stringstream spec(inputs[static_cast<std::size_t>(c)]);
      for (std::string part; std::getline(spec, part, '+');) group.push_back(part);
      const bool overlay = group.size() > 1;
      for (int row = 0; row < 2; ++row) {
        vtkNew<vtkRenderer> renderer;
        for (const std::string& file : group) {
          const hmr::TriangleMesh mesh = hmr::readMesh(file);
          vtkNew<vtkPolyData> poly = toPolyData(mesh);
          vtkNew<vtkPolyDataMapper> mapper;
          vtkNew<vtkActor> actor;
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
        if (zup) {  // sensor frame: z up; "front" looks from the sensor, "side" from the left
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
        camera->Zoom(1.1);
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

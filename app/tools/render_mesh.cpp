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
#include <vtkWindowToImageFilter.h>

#include <CLI/CLI.hpp>
#include <cstdio>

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
  bool edges = false;
  int size = 420;
  app.add_option("meshes", inputs, "OBJ or PLY meshes")->required()->check(CLI::ExistingFile);
  app.add_option("--out", out, "Output PNG")->required();
  app.add_option("--title", title, "Caption");
  app.add_option("--size", size, "Pixels per view")->capture_default_str();
  app.add_flag("--edges", edges, "Draw triangle edges");
  CLI11_PARSE(app, argc, argv);
  try {
    vtkNew<vtkRenderWindow> window;
    window->SetOffScreenRendering(1);
    const int cols = static_cast<int>(inputs.size());
    window->SetSize(size * cols, 2 * size);
    for (int c = 0; c < cols; ++c) {
      const hmr::TriangleMesh mesh = hmr::readMesh(inputs[static_cast<std::size_t>(c)]);
      vtkNew<vtkPolyData> poly = toPolyData(mesh);
      vtkNew<vtkPolyDataNormals> normals;
      normals->SetInputData(poly);
      normals->SetFeatureAngle(60);
      for (int row = 0; row < 2; ++row) {
        vtkNew<vtkPolyDataMapper> mapper;
        mapper->SetInputConnection(normals->GetOutputPort());
        vtkNew<vtkActor> actor;
        actor->SetMapper(mapper);
        actor->GetProperty()->SetColor(0.85, 0.72, 0.62);
        if (edges) {
          actor->GetProperty()->EdgeVisibilityOn();
          actor->GetProperty()->SetEdgeColor(0.35, 0.25, 0.2);
        }
        vtkNew<vtkRenderer> renderer;
        renderer->SetViewport(static_cast<double>(c) / cols, row == 0 ? 0.5 : 0.0,
                              static_cast<double>(c + 1) / cols, row == 0 ? 1.0 : 0.5);
        renderer->SetBackground(1, 1, 1);
        renderer->AddActor(actor);
        // Model frame: y up, z forward (the body faces +z), x to the body's left.
        vtkCamera* camera = renderer->GetActiveCamera();
        camera->SetViewUp(0, 1, 0);
        camera->SetFocalPoint(0, 0, 0);
        camera->SetPosition(row == 0 ? 0 : -1, 0, row == 0 ? 1 : 0);
        camera->ParallelProjectionOn();
        renderer->ResetCamera();
        camera->Zoom(1.1);
        if (row == 0) {
          vtkNew<vtkTextActor> label;
          std::string name = inputs[static_cast<std::size_t>(c)];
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

// Cameras: a person's front, side and top views and the whole scene, turned by the panel's orbit.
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
  const Eigen::Vector3d offset =
      Eigen::Vector3d(lo.x() - 0.55 * span, centre.y(), 0.45 * span + 2) - focal;
  const Eigen::Vector3d eye =
      focal + offset.norm() / zoom *
                  orbitDirection(offset.normalized(), panel.orbit_deg, panel.elevation_deg);
  camera->SetFocalPoint(focal.data());
  camera->SetPosition(eye.data());
  camera->SetViewUp(0, 0, 1);
  renderer->ResetCameraClippingRange();
}

}  // namespace hmr::widgets::draw

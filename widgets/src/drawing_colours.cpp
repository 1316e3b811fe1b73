// Colours: persons by id, the error ramp, point colouring by mode, the MPERE lookup table.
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

}  // namespace hmr::widgets::draw

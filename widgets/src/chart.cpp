// Scatter charts through vtkChartXY into the headless render window of renderer.cpp.
#include "hmr/widgets/chart.h"

#include <fmt/format.h>
#include <vtkAxis.h>
#include <vtkChartXY.h>
#include <vtkContextScene.h>
#include <vtkContextView.h>
#include <vtkDoubleArray.h>
#include <vtkNew.h>
#include <vtkPen.h>
#include <vtkPlotPoints.h>
#include <vtkRenderWindow.h>
#include <vtkRenderer.h>
#include <vtkTable.h>
#include <vtkTextProperty.h>

#include <algorithm>
#include <cmath>

#include "hmr/core/error.h"
#include "hmr/widgets/renderer.h"

namespace hmr::widgets {

std::pair<double, double> ChartImage::toPixel(double x, double y) const {
  const auto tx = [&](double v) { return log_x ? std::log10(std::max(v, 1e-12)) : v; };
  const double fx = (tx(x) - tx(x_min)) / std::max(1e-12, tx(x_max) - tx(x_min));
  const double fy = (y - y_min) / std::max(1e-12, y_max - y_min);
  return {left + fx * (right - left), bottom - fy * (bottom - top)};
}

std::optional<std::pair<std::size_t, std::size_t>> ChartImage::nearest(const ScatterChart& chart,
                                                                       double px, double py,
                                                                       double radius) const {
  std::optional<std::pair<std::size_t, std::size_t>> best;
  double best_d2 = radius * radius;
  for (std::size_t s = 0; s < chart.series.size(); ++s) {
    for (std::size_t i = 0; i < chart.series[s].x.size(); ++i) {
      const auto [x, y] = toPixel(chart.series[s].x[i], chart.series[s].y[i]);
      const double d2 = (x - px) * (x - px) + (y - py) * (y - py);
      if (d2 <= best_d2) {
        best_d2 = d2;
        best = std::make_pair(s, i);
      }
    }
  }
  return best;
}

ChartImage renderScatterChart(const ScatterChart& chart, int width, int height) {
  for (const ScatterSeries& s : chart.series) {
    if (s.x.size() != s.y.size())
      throw InputError(fmt::format("chart series '{}': {} x values but {} y values", s.name,
                                   s.x.size(), s.y.size()));
  }
  Renderer renderer(width, height);  // the EGL context and window
  ChartImage out;
  out.log_x = chart.log_x;
  renderer.drawWith([&](vtkRenderWindow* window) {
    vtkNew<vtkContextView> view;
    view->SetRenderWindow(window);
    view->GetRenderer()->SetBackground(1, 1, 1);
    vtkNew<vtkChartXY> xy;
    view->GetScene()->AddItem(xy);
    xy->SetTitle(chart.title);
    xy->GetTitleProperties()->SetFontSize(16);
    xy->GetAxis(vtkAxis::BOTTOM)->SetTitle(chart.x_label);
    xy->GetAxis(vtkAxis::LEFT)->SetTitle(chart.y_label);
    xy->GetAxis(vtkAxis::BOTTOM)->SetLogScale(chart.log_x);
    xy->SetShowLegend(chart.series.size() > 1);
    std::vector<vtkSmartPointer<vtkTable>> tables;
    auto add = [&](const std::string& name, const std::vector<double>& x,
                   const std::vector<double>& y, const std::array<unsigned char, 3>& rgb,
                   float width_px) {
      auto table = vtkSmartPointer<vtkTable>::New();
      vtkNew<vtkDoubleArray> ax, ay;
      ax->SetName("x");
      ay->SetName(name.empty() ? "y" : name.c_str());
      for (std::size_t i = 0; i < x.size(); ++i) {
        ax->InsertNextValue(x[i]);
        ay->InsertNextValue(y[i]);
      }
      table->AddColumn(ax);
      table->AddColumn(ay);
      auto* plot = vtkPlotPoints::SafeDownCast(xy->AddPlot(vtkChart::POINTS));
      plot->SetInputData(table, 0, 1);
      plot->SetColor(rgb[0], rgb[1], rgb[2], 255);
      plot->SetWidth(width_px);
      plot->SetMarkerStyle(vtkPlotPoints::CIRCLE);
      plot->SetMarkerSize(width_px);
      tables.push_back(table);
    };
    for (const ScatterSeries& s : chart.series) {
      if (!s.x.empty()) add(s.name, s.x, s.y, s.colour, 6);
    }
    if (chart.highlight_series >= 0 &&
        static_cast<std::size_t>(chart.highlight_series) < chart.series.size()) {
      const ScatterSeries& s = chart.series[static_cast<std::size_t>(chart.highlight_series)];
      if (chart.highlight_index < s.x.size())
        add("selected", {s.x[chart.highlight_index]}, {s.y[chart.highlight_index]}, {230, 30, 30},
            14);
    }
    window->Render();  // lays the chart out (axes ranges, plot area)
    xy->RecalculateBounds();
    window->Render();
    const int* p1 = xy->GetPoint1();  // the plot area: bottom left
    const int* p2 = xy->GetPoint2();  // top right
    out.left = p1[0];
    out.right = p2[0];
    out.bottom = height - p1[1];
    out.top = height - p2[1];
    vtkAxis* bx = xy->GetAxis(vtkAxis::BOTTOM);
    vtkAxis* ly = xy->GetAxis(vtkAxis::LEFT);
    out.x_min = chart.log_x ? std::pow(10.0, bx->GetMinimum()) : bx->GetMinimum();
    out.x_max = chart.log_x ? std::pow(10.0, bx->GetMaximum()) : bx->GetMaximum();
    if (chart.log_x && !bx->GetLogScaleActive()) {  // VTK fell back to linear
      out.log_x = false;
      out.x_min = bx->GetMinimum();
      out.x_max = bx->GetMaximum();
    }
    out.y_min = ly->GetMinimum();
    out.y_max = ly->GetMaximum();
  });
  out.image = renderer.capture();
  return out;
}

}  // namespace hmr::widgets

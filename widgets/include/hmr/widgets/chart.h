#pragma once
// Scatter charts drawn with VTK's chart classes (vtkChartXY), headless like every render here:
// error against number of points for the studio's failure panel and `hmr eval --plot`. The
// layout of the result maps pixels back to data, so a click on a point can select it.
#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "hmr/widgets/image.h"

namespace hmr::widgets {

struct ScatterSeries {
  std::string name;
  std::vector<double> x, y;
  std::array<unsigned char, 3> colour = {40, 90, 200};
};

struct ScatterChart {
  std::string title, x_label, y_label;
  std::vector<ScatterSeries> series;
  bool log_x = false;
  int highlight_series = -1;  // one point drawn large (the selection)
  std::size_t highlight_index = 0;
};

struct ChartImage {
  Image image;
  // The plot area in pixels (x right, y down, from the top left) and the data range it shows.
  double left = 0, top = 0, right = 0, bottom = 0;
  double x_min = 0, x_max = 1, y_min = 0, y_max = 1;
  bool log_x = false;
  // The point of `chart` nearest to a pixel, within `radius` pixels: (series, index).
  std::optional<std::pair<std::size_t, std::size_t>> nearest(const ScatterChart& chart, double px,
                                                             double py, double radius = 8) const;
  std::pair<double, double> toPixel(double x, double y) const;
};

// Renders the chart headless (a Mesa surfaceless EGL context of its own); hmr::IoError when none
// can be made, hmr::InputError for a series whose x and y differ in length.
ChartImage renderScatterChart(const ScatterChart& chart, int width, int height);

}  // namespace hmr::widgets

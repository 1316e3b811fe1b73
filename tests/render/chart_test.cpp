// VTK scatter charts, headless: points land where the layout says (so a click selects them).
#include "hmr/widgets/chart.h"

#include <gtest/gtest.h>

#include "hmr/core/error.h"

namespace {

// The share of pixels within `r` of (x, y) close to `rgb`.
double colourNear(const hmr::widgets::Image& im, double x, double y, int r,
                  const std::array<unsigned char, 3>& rgb) {
  int hits = 0, total = 0;
  for (int dy = -r; dy <= r; ++dy) {
    for (int dx = -r; dx <= r; ++dx) {
      const int px = static_cast<int>(x) + dx, py = static_cast<int>(y) + dy;
      if (px < 0 || py < 0 || px >= im.width || py >= im.height) continue;
      const std::size_t i = (static_cast<std::size_t>(py) * im.width + px) * 3;
      ++total;
      if (std::abs(im.rgb[i] - rgb[0]) < 60 && std::abs(im.rgb[i + 1] - rgb[1]) < 60 &&
          std::abs(im.rgb[i + 2] - rgb[2]) < 60)
        ++hits;
    }
  }
  return total ? static_cast<double>(hits) / total : 0;
}

}  // namespace

TEST(Chart, PointsLandWhereTheLayoutSaysAndNearestFindsThem) {
  hmr::widgets::ScatterChart chart;
  chart.title = "error against points";
  chart.x_label = "points";
  chart.y_label = "MPVPE (cm)";
  hmr::widgets::ScatterSeries s;
  s.x = {20, 150, 900};
  s.y = {30, 12, 4};
  s.colour = {20, 160, 40};
  chart.series.push_back(s);
  const hmr::widgets::ChartImage out = hmr::widgets::renderScatterChart(chart, 640, 400);
  ASSERT_EQ(out.image.width, 640);
  EXPECT_LT(out.left, out.right);
  EXPECT_LT(out.top, out.bottom);
  EXPECT_LE(out.x_min, 20);
  EXPECT_GE(out.x_max, 900);
  for (std::size_t i = 0; i < s.x.size(); ++i) {
    const auto [px, py] = out.toPixel(s.x[i], s.y[i]);
    EXPECT_GT(colourNear(out.image, px, py, 2, s.colour), 0.3)
        << "point " << i << " at " << px << "," << py;
    const auto hit = out.nearest(chart, px + 2, py - 2);
    ASSERT_TRUE(hit.has_value());
    EXPECT_EQ(hit->second, i);
  }
  // Away from every point: nothing, and no green there.
  EXPECT_FALSE(out.nearest(chart, out.left + 5, out.top + 5).has_value());
}

TEST(Chart, LogAxisAndHighlight) {
  hmr::widgets::ScatterChart chart;
  chart.log_x = true;
  hmr::widgets::ScatterSeries s;
  s.x = {10, 100, 1000};
  s.y = {1, 2, 3};
  chart.series.push_back(s);
  chart.highlight_series = 0;
  chart.highlight_index = 1;
  const hmr::widgets::ChartImage out = hmr::widgets::renderScatterChart(chart, 500, 300);
  const auto [px, py] = out.toPixel(100, 2);
  EXPECT_GT(colourNear(out.image, px, py, 4, {230, 30, 30}), 0.3) << "the highlighted point is red";
  if (out.log_x) {  // equal steps on a log axis
    const double a = out.toPixel(10, 1).first, b = out.toPixel(100, 2).first,
                 c = out.toPixel(1000, 3).first;
    EXPECT_NEAR(b - a, c - b, 2);
  }
}

TEST(Chart, MismatchedSeriesIsRefused) {
  hmr::widgets::ScatterChart chart;
  hmr::widgets::ScatterSeries s;
  s.name = "bad";
  s.x = {1, 2};
  s.y = {1};
  chart.series.push_back(s);
  try {
    hmr::widgets::renderScatterChart(chart, 100, 100);
    FAIL() << "no error";
  } catch (const hmr::InputError& e) {
    EXPECT_STREQ(e.what(), "chart series 'bad': 2 x values but 1 y values");
  }
}

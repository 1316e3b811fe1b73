// Panel layouts: the scene view, a person's views, the MPERE view, mesh columns, the report sheet.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "hmr/core/error.h"
#include "hmr/widgets/renderer.h"

namespace hmr::widgets {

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

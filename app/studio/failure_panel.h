#pragma once
// The failure panel: every person of the loaded frames, sortable by error, fit cost or points;
// a VTK chart of error against number of points (click a point to select that person and
// frame); per-joint errors of the selected person when the frame has ground truth.
#include <QWidget>
#include <vector>

#include "document.h"
#include "hmr/widgets/chart.h"

class QLabel;
class QTableWidget;
class QPushButton;

namespace hmr::studio {

class ChartView;

class FailurePanel : public QWidget {
  Q_OBJECT

 public:
  FailurePanel(const Document& document, QWidget* parent = nullptr);
  void refresh();  // recompute every row and the chart (after loads and edits)
  void showPerson(std::size_t frame, int person);  // per-joint errors, highlighted point
  std::size_t rows() const { return entries_.size(); }
  // The chart's layout and data, for tests: where each row's point is drawn.
  const widgets::ChartImage& chartImage() const { return chart_image_; }
  const widgets::ScatterChart& chart() const { return chart_; }
  std::pair<std::size_t, int> entryPerson(std::size_t i) const {
    return {entries_.at(i).frame, entries_.at(i).person};
  }
  ChartView* chartView() { return chart_view_; }
  QTableWidget* table() { return table_; }
  QPushButton* loadAllButton() { return load_all_; }

 signals:
  void personActivated(std::size_t frame, int person);
  void loadAllRequested();

 private:
  struct Entry {
    std::size_t frame;
    int person;
    int id;
    int points;
    double mpere, mpjpe, mpvpe, cost;
    bool truth;
  };
  void drawChart();

  const Document& doc_;
  std::vector<Entry> entries_;
  widgets::ScatterChart chart_;
  widgets::ChartImage chart_image_;
  QTableWidget* table_ = nullptr;
  QTableWidget* joints_ = nullptr;
  ChartView* chart_view_ = nullptr;
  QPushButton* load_all_ = nullptr;
  QLabel* summary_ = nullptr;
  int selected_ = -1;  // entry index
};

// Shows a chart image; a click on a point reports it.
class ChartView : public QWidget {
  Q_OBJECT

 public:
  using QWidget::QWidget;
  void setImage(const QImage& image);
  QSize sizeHint() const override { return {520, 300}; }

 signals:
  void clickedAt(QPointF pixel);
  void resized();

 protected:
  void paintEvent(QPaintEvent*) override;
  void mouseReleaseEvent(QMouseEvent*) override;
  void resizeEvent(QResizeEvent*) override;

 private:
  QImage image_;
};

}  // namespace hmr::studio

#include "failure_panel.h"

#include <fmt/format.h>

#include <QHeaderView>
#include <QLabel>
#include <QMouseEvent>
#include <QPainter>
#include <QPushButton>
#include <QSplitter>
#include <QTableWidget>
#include <QVBoxLayout>

#include "hmr/core/log.h"
#include "hmr/metrics/metrics.h"
#include "hmr/widgets/scene.h"
#include "table_items.h"

namespace hmr::studio {

void ChartView::setImage(const QImage& image) {
  image_ = image;
  update();
}

void ChartView::paintEvent(QPaintEvent*) {
  QPainter painter(this);
  painter.fillRect(rect(), Qt::white);
  if (!image_.isNull()) painter.drawImage(0, 0, image_);
}

void ChartView::mouseReleaseEvent(QMouseEvent* e) {
  if (e->button() == Qt::LeftButton) emit clickedAt(e->localPos());
}

void ChartView::resizeEvent(QResizeEvent*) {
  emit resized();
}

FailurePanel::FailurePanel(const Document& document, QWidget* parent)
    : QWidget(parent), doc_(document) {
  auto* layout = new QVBoxLayout(this);
  layout->setContentsMargins(2, 2, 2, 2);
  auto* top = new QHBoxLayout;
  summary_ = new QLabel("no frames loaded");
  load_all_ = new QPushButton("Load every frame");
  load_all_->setToolTip("Read (or reconstruct) every frame of the sequence on a worker thread");
  top->addWidget(summary_, 1);
  top->addWidget(load_all_);
  layout->addLayout(top);
  auto* split = new QSplitter(Qt::Horizontal);
  table_ = new QTableWidget(0, 7);
  table_->setObjectName("failureTable");
  table_->setHorizontalHeaderLabels(
      {"frame", "id", "points", "MPERE", "MPJPE cm", "MPVPE cm", "fit cost"});
  table_->setSelectionBehavior(QAbstractItemView::SelectRows);
  table_->setSelectionMode(QAbstractItemView::SingleSelection);
  table_->verticalHeader()->hide();
  table_->horizontalHeader()->setSectionResizeMode(QHeaderView::ResizeToContents);
  table_->setSortingEnabled(true);
  chart_view_ = new ChartView;
  joints_ = new QTableWidget(0, 2);
  joints_->setHorizontalHeaderLabels({"joint", "error cm"});
  joints_->verticalHeader()->hide();
  joints_->horizontalHeader()->setSectionResizeMode(QHeaderView::ResizeToContents);
  joints_->setMinimumWidth(170);
  joints_->setSortingEnabled(true);
  split->addWidget(table_);
  split->addWidget(chart_view_);
  split->addWidget(joints_);
  split->setStretchFactor(0, 3);
  split->setStretchFactor(1, 4);
  split->setStretchFactor(2, 1);
  layout->addWidget(split);
  connect(load_all_, &QPushButton::clicked, this, &FailurePanel::loadAllRequested);
  connect(table_, &QTableWidget::itemSelectionChanged, this, [this] {
    const auto rows = table_->selectionModel()->selectedRows();
    if (rows.empty()) return;
    const int e = table_->item(rows.front().row(), 0)->data(Qt::UserRole).toInt();
    if (e == selected_) return;
    const Entry& entry = entries_[static_cast<std::size_t>(e)];
    emit personActivated(entry.frame, entry.person);
  });
  connect(chart_view_, &ChartView::clickedAt, this, [this](QPointF at) {
    const auto hit = chart_image_.nearest(chart_, at.x(), at.y());
    if (!hit) return;
    const Entry& entry = entries_[hit->second];
    emit personActivated(entry.frame, entry.person);
  });
  connect(chart_view_, &ChartView::resized, this, [this] { drawChart(); });
}

void FailurePanel::refresh() {
  entries_.clear();
  int frames = 0;
  for (std::size_t f = 0; f < doc_.frameCount(); ++f) {
    if (!doc_.isLoaded(f)) continue;
    ++frames;
    const StudioFrame& frame = doc_.frame(f);
    for (std::size_t i = 0; i < frame.persons.size(); ++i) {
      const StudioPerson& p = frame.persons[i];
      if (p.deleted || !p.result.reconstructed) continue;
      const widgets::PersonLayer layer =
          widgets::personLayer(p.result, frame.frame.persons, doc_.model());
      const widgets::PersonMetrics& m = layer.metrics;
      entries_.push_back({f, static_cast<int>(i), p.result.id, p.result.num_points,
                          m.has_truth ? m.mpere : m.self_mpere, m.mpjpe, m.mpvpe,
                          p.result.fit.final_cost, m.has_truth});
    }
  }
  summary_->setText(QString::fromStdString(
      fmt::format("{} persons in {} of {} frames", entries_.size(), frames, doc_.frameCount())));
  table_->blockSignals(true);
  table_->setSortingEnabled(false);
  table_->setRowCount(static_cast<int>(entries_.size()));
  for (std::size_t e = 0; e < entries_.size(); ++e) {
    const Entry& x = entries_[e];
    const int r = static_cast<int>(e);
    auto* frame = new QTableWidgetItem(QString::fromStdString(doc_.frameRef(x.frame).id));
    frame->setData(Qt::UserRole, r);
    frame->setFlags(frame->flags() & ~Qt::ItemIsEditable);
    table_->setItem(r, 0, frame);
    table_->setItem(r, 1, numberItem(x.id, 0));
    table_->setItem(r, 2, numberItem(x.points, 0));
    table_->setItem(r, 3, numberItem(x.mpere, 3));
    table_->setItem(r, 4, x.truth ? numberItem(100 * x.mpjpe, 1) : textItem("-"));
    table_->setItem(r, 5, x.truth ? numberItem(100 * x.mpvpe, 1) : textItem("-"));
    table_->setItem(r, 6, numberItem(x.cost, 2));
  }
  table_->setSortingEnabled(true);
  table_->sortByColumn(3, Qt::DescendingOrder);  // the worst first
  table_->blockSignals(false);
  selected_ = -1;
  drawChart();
}

void FailurePanel::drawChart() {
  chart_ = {};
  chart_.title = "MPERE against points per person";
  chart_.x_label = "points on the person (log)";
  chart_.y_label = "MPERE";
  chart_.log_x = true;
  widgets::ScatterSeries s;
  s.name = "persons";
  for (const Entry& e : entries_) {
    s.x.push_back(std::max(1, e.points));
    s.y.push_back(e.mpere);
  }
  chart_.series.push_back(std::move(s));
  if (selected_ >= 0) {
    chart_.highlight_series = 0;
    chart_.highlight_index = static_cast<std::size_t>(selected_);
  }
  const int w = std::max(200, chart_view_->width()), h = std::max(150, chart_view_->height());
  try {
    chart_image_ = widgets::renderScatterChart(chart_, w, h);
    const widgets::Image& im = chart_image_.image;
    chart_view_->setImage(
        QImage(im.rgb.data(), im.width, im.height, im.width * 3, QImage::Format_RGB888).copy());
  } catch (const std::exception& e) {
    logger().error("failure panel chart: {}", e.what());
  }
}

void FailurePanel::showPerson(std::size_t frame, int person) {
  selected_ = -1;
  for (std::size_t e = 0; e < entries_.size(); ++e) {
    if (entries_[e].frame == frame && entries_[e].person == person) selected_ = static_cast<int>(e);
  }
  table_->blockSignals(true);
  for (int r = 0; r < table_->rowCount(); ++r) {
    if (table_->item(r, 0)->data(Qt::UserRole).toInt() == selected_) table_->selectRow(r);
  }
  table_->blockSignals(false);
  joints_->setSortingEnabled(false);
  joints_->setRowCount(0);
  if (selected_ >= 0 && doc_.isLoaded(frame)) {
    const StudioFrame& f = doc_.frame(frame);
    const StudioPerson& p = f.persons[static_cast<std::size_t>(person)];
    for (const PersonAnnotation& a : f.frame.persons) {
      if (a.id != p.result.annotation_id || !a.params) continue;
      const JointPositions truth = doc_.model().forward(*a.params).joints;
      joints_->setRowCount(kNumJoints);
      for (int j = 0; j < kNumJoints; ++j) {
        joints_->setItem(j, 0, new QTableWidgetItem(kSmplJointNames[static_cast<std::size_t>(j)]));
        joints_->setItem(j, 1, numberItem(100 * (p.result.joints.row(j) - truth.row(j)).norm(), 1));
      }
    }
  }
  joints_->setSortingEnabled(true);
  joints_->sortByColumn(1, Qt::DescendingOrder);
  drawChart();
}

}  // namespace hmr::studio

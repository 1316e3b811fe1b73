#include "track_panel.h"

#include <fmt/format.h>

#include <QCheckBox>
#include <QHBoxLayout>
#include <QHeaderView>
#include <QLabel>
#include <QMouseEvent>
#include <QPainter>
#include <QPushButton>
#include <QSpinBox>
#include <QTableWidget>
#include <QVBoxLayout>
#include <algorithm>

#include "table_items.h"

namespace hmr::studio {
namespace {

QString q(const std::string& s) {
  return QString::fromStdString(s);
}

// Green (MPERE 0.05 or less) through yellow to red (0.20 or more).
QColor errorColour(double mpere) {
  const double s = std::clamp((mpere - 0.05) / 0.15, 0.0, 1.0);
  return QColor::fromHsvF((1 - s) / 3.0, 0.75, 0.9);
}

}  // namespace

void TrackStrip::setCells(std::vector<StripCell> cells, std::size_t current) {
  cells_ = std::move(cells);
  current_ = current;
  update();
}

void TrackStrip::paintEvent(QPaintEvent*) {
  QPainter painter(this);
  painter.fillRect(rect(), palette().window());
  if (cells_.empty()) {
    painter.drawText(rect(), Qt::AlignCenter, "select a person with a track");
    return;
  }
  const double w = static_cast<double>(width()) / static_cast<double>(cells_.size());
  const int h = height();
  for (std::size_t i = 0; i < cells_.size(); ++i) {
    const StripCell& c = cells_[i];
    const QRectF cell(static_cast<double>(i) * w, 4, std::max(1.0, w - 1), h - 14);
    painter.fillRect(cell, c.present ? errorColour(c.mpere) : QColor(200, 200, 200));
    if (c.propagated) painter.fillRect(QRectF(cell.left(), h - 7, cell.width(), 3), Qt::blue);
    if (c.edited && !c.propagated)
      painter.fillRect(QRectF(cell.left(), h - 7, cell.width(), 3), QColor(120, 0, 160));
    if (c.keyframe) {  // a black diamond
      const QPointF m = cell.center();
      const double r = std::min(5.0, cell.width() / 2);
      const QPointF diamond[4] = {
          {m.x(), m.y() - r}, {m.x() + r, m.y()}, {m.x(), m.y() + r}, {m.x() - r, m.y()}};
      painter.setBrush(Qt::black);
      painter.setPen(Qt::NoPen);
      painter.drawPolygon(diamond, 4);
    }
    if (i == current_) {
      painter.setBrush(Qt::NoBrush);
      painter.setPen(QPen(Qt::black, 2));
      painter.drawRect(cell.adjusted(0, -3, 0, 3));
    }
  }
}

void TrackStrip::mouseReleaseEvent(QMouseEvent* e) {
  if (e->button() != Qt::LeftButton || cells_.empty() || width() <= 0) return;
  const double w = static_cast<double>(width()) / static_cast<double>(cells_.size());
  const auto i = static_cast<std::size_t>(std::max(0.0, e->localPos().x() / w));
  emit frameClicked(std::min(i, cells_.size() - 1));
}

TrackPanel::TrackPanel(const Session& session, QWidget* parent)
    : QWidget(parent), session_(session) {
  auto* layout = new QVBoxLayout(this);
  layout->setContentsMargins(2, 2, 2, 2);
  auto* top = new QHBoxLayout;
  summary_ = new QLabel("no tracks");
  load_all_ = new QPushButton("Load every frame");
  load_all_->setObjectName("tracksLoadAll");
  load_all_->setToolTip("Tracks span frames: edits reach only the loaded ones");
  follow_ = new QCheckBox("Follow");
  follow_->setObjectName("follow");
  follow_->setToolTip("Keep the selected track's person selected when the frame changes (play)");
  top->addWidget(summary_, 1);
  top->addWidget(follow_);
  top->addWidget(load_all_);
  layout->addLayout(top);

  table_ = new QTableWidget(0, 8);
  table_->setObjectName("trackTable");
  table_->setHorizontalHeaderLabels(
      {"track", "frames", "points", "score", "edited", "keyframes", "propagated", "state"});
  table_->setSelectionBehavior(QAbstractItemView::SelectRows);
  table_->setSelectionMode(QAbstractItemView::SingleSelection);
  table_->verticalHeader()->hide();
  table_->horizontalHeader()->setSectionResizeMode(QHeaderView::ResizeToContents);
  table_->horizontalHeader()->setStretchLastSection(true);
  table_->setSortingEnabled(true);
  layout->addWidget(table_, 1);

  strip_ = new TrackStrip;
  strip_->setObjectName("trackStrip");
  strip_->setToolTip(
      "The selected track over the timeline: colour the body's MPERE against its rest pose "
      "(green 0.05, red 0.20), grey no person; diamond keyframe, blue bar propagated, purple "
      "bar edited; click: that frame");
  layout->addWidget(strip_);

  auto* buttons = new QHBoxLayout;
  auto add = [&](const char* name, const char* text, const char* tip, auto signal) {
    auto* b = new QPushButton(text);
    b->setObjectName(name);
    b->setToolTip(tip);
    buttons->addWidget(b);
    connect(b, &QPushButton::clicked, this, signal);
    return b;
  };
  count_ = new QSpinBox;
  count_->setObjectName("propagateCount");
  count_->setRange(1, 1000);
  count_->setValue(20);
  count_->setSuffix(" frames");
  count_->setToolTip("How many frames Propagate reaches");
  add("propagateBack", "\u25c0 Propagate",
      "Carry this person's corrections to the preceding frames of the track and refit them",
      [this] { emit propagateRequested(-propagateCount()); });
  buttons->addWidget(count_);
  add("propagateForward", "Propagate \u25b6",
      "Carry this person's corrections to the following frames of the track and refit them",
      [this] { emit propagateRequested(propagateCount()); });
  add("keyframe", "Keyframe", "Mark or unmark this frame of the track as a keyframe",
      &TrackPanel::keyframeRequested);
  add("interpolate", "Interpolate",
      "Refit the frames between keyframes with the keyframes' interpolated pose as corrections",
      &TrackPanel::interpolateRequested);
  add("merge", "Merge...", "Join another track into this one", &TrackPanel::mergeRequested);
  add("split", "Split here", "This frame and the later ones become a new track",
      &TrackPanel::splitRequested);
  add("deleteTrack", "Delete track", "Delete the person in every frame of the track",
      &TrackPanel::deleteRequested);
  add("lockShape", "Lock shape",
      "Every frame of the track takes this body's shape and keeps it in refits",
      &TrackPanel::lockShapeRequested);
  add("smoothTrack", "Smooth",
      "Refine the track's bodies over time (joints and meshes smoothed along the track, then "
      "each body fitted to its points); corrected frames are kept and trusted most",
      &TrackPanel::smoothRequested);
  add("exportTrack", "Export...", "The track's motion as an AMASS-layout .npz and a .bvh",
      &TrackPanel::exportRequested);
  buttons->addStretch(1);
  layout->addLayout(buttons);

  connect(load_all_, &QPushButton::clicked, this, &TrackPanel::loadAllRequested);
  connect(strip_, &TrackStrip::frameClicked, this,
          [this](std::size_t i) { emit frameActivated(i); });
  connect(table_, &QTableWidget::itemSelectionChanged, this, [this] {
    if (filling_) return;
    const auto rows = table_->selectionModel()->selectedRows();
    if (rows.empty()) return;
    const int t = table_->item(rows.front().row(), 0)->data(Qt::UserRole).toInt();
    if (t < 0 || t >= static_cast<int>(tracks_.size())) return;
    const TrackInfo& track = tracks_[static_cast<std::size_t>(t)];
    if (selected_ && selected_->id == track.id && selected_->sequence == track.sequence) return;
    emit trackActivated(track.persons.front().frame, track.persons.front().id);
  });
}

QPushButton* TrackPanel::button(const QString& object_name) const {
  return findChild<QPushButton*>(object_name);
}

bool TrackPanel::following() const {
  return follow_->isChecked();
}

int TrackPanel::propagateCount() const {
  return count_->value();
}

void TrackPanel::refresh(std::size_t frame, int person_id,
                         const std::optional<std::pair<std::string, int>>& shown) {
  const Document& doc = session_.document();
  std::size_t loaded = 0;
  for (std::size_t f = 0; f < doc.frameCount(); ++f) loaded += doc.isLoaded(f) ? 1 : 0;
  tracks_ = session_.tracks();
  selected_ = session_.track({frame, person_id});
  for (const TrackInfo& t : tracks_)
    if (!selected_ && shown && t.sequence == shown->first && t.id == shown->second) selected_ = t;
  summary_->setText(q(fmt::format("{} tracks in {} of {} frames loaded", tracks_.size(), loaded,
                                  doc.frameCount())));
  load_all_->setEnabled(loaded < doc.frameCount());
  filling_ = true;
  table_->setSortingEnabled(false);
  table_->setRowCount(static_cast<int>(tracks_.size()));
  int selected_row = -1;
  for (std::size_t i = 0; i < tracks_.size(); ++i) {
    const TrackInfo& t = tracks_[i];
    const int row = static_cast<int>(i);
    auto* id = numberItem(t.id, 0);
    id->setData(Qt::UserRole, row);
    table_->setItem(row, 0, id);
    table_->setItem(row, 1, numberItem(static_cast<double>(t.persons.size()), 0));
    table_->setItem(row, 2, numberItem(t.mean_points, 0));
    table_->setItem(row, 3, numberItem(t.mean_score, 2));
    table_->setItem(row, 4, numberItem(t.edited, 0));
    table_->setItem(row, 5, numberItem(t.keyframes, 0));
    table_->setItem(row, 6, numberItem(t.propagated, 0));
    std::string state = t.shape_locked ? "shape locked" : "";
    if (t.deleted == static_cast<int>(t.persons.size()))
      state = "deleted";
    else if (t.deleted > 0)
      state += fmt::format("{}{} deleted", state.empty() ? "" : ", ", t.deleted);
    table_->setItem(row, 7, textItem(q(state)));
    if (selected_ && t.id == selected_->id && t.sequence == selected_->sequence) selected_row = row;
  }
  table_->setSortingEnabled(true);
  table_->clearSelection();
  if (selected_row >= 0) {
    for (int r = 0; r < table_->rowCount(); ++r)
      if (table_->item(r, 0)->data(Qt::UserRole).toInt() == selected_row) table_->selectRow(r);
  }
  filling_ = false;

  std::vector<StripCell> cells(doc.frameCount());
  if (selected_) {
    for (const PersonKey& k : selected_->persons) {
      const StudioPerson* p = session_.person(k);
      if (p == nullptr || p->deleted) continue;
      StripCell& c = cells[k.frame];
      c.present = true;
      c.mpere = p->result.self_check_mpere;
      c.keyframe = p->keyframe;
      c.propagated = p->propagated_from >= 0;
      c.edited = p->edited;
    }
  } else {
    cells.clear();
  }
  strip_->setCells(std::move(cells), frame);
  for (const char* name : {"propagateBack", "propagateForward", "keyframe", "interpolate", "merge",
                           "split", "deleteTrack", "lockShape", "smoothTrack", "exportTrack"})
    button(name)->setEnabled(selected_.has_value());
}

}  // namespace hmr::studio

#pragma once
// The track panel: every track of the loaded frames (id, frames, points, score, edits) and the
// selected track's strip over the timeline (one cell per frame: the body's error as colour,
// keyframes, propagated and edited frames marked, the frame shown outlined; a click goes to
// that frame). The buttons ask the window for the edits (session.h); the panel only shows.
#include <QWidget>
#include <optional>
#include <vector>

#include "session.h"

class QCheckBox;
class QLabel;
class QPushButton;
class QSpinBox;
class QTableWidget;

namespace hmr::studio {

// One frame of the selected track in the strip.
struct StripCell {
  bool present = false;  // the track has a (not deleted) person in this frame
  double mpere = 0;      // the body's MPERE against its own rest pose (self check)
  bool keyframe = false, propagated = false, edited = false;
};

class TrackStrip : public QWidget {
  Q_OBJECT

 public:
  using QWidget::QWidget;
  void setCells(std::vector<StripCell> cells, std::size_t current);
  const std::vector<StripCell>& cells() const { return cells_; }
  QSize sizeHint() const override { return {600, 34}; }
  QSize minimumSizeHint() const override { return {120, 34}; }

 signals:
  void frameClicked(std::size_t frame);

 protected:
  void paintEvent(QPaintEvent*) override;
  void mouseReleaseEvent(QMouseEvent*) override;

 private:
  std::vector<StripCell> cells_;
  std::size_t current_ = 0;
};

class TrackPanel : public QWidget {
  Q_OBJECT

 public:
  explicit TrackPanel(const Session& session, QWidget* parent = nullptr);
  // The rows again, the track of the person (frame, id) selected (none: `shown`, the
  // (sequence, track id) followed, when given), its strip with `frame` outlined.
  void refresh(std::size_t frame, int person_id,
               const std::optional<std::pair<std::string, int>>& shown = std::nullopt);
  std::optional<TrackInfo> selectedTrack() const { return selected_; }
  bool following() const;
  int propagateCount() const;
  QTableWidget* table() { return table_; }
  TrackStrip* strip() { return strip_; }
  QPushButton* button(const QString& object_name) const;

 signals:
  void trackActivated(std::size_t frame, int person_id);  // a row: its first frame
  void frameActivated(std::size_t frame);                 // a strip cell
  void loadAllRequested();
  void propagateRequested(int count);  // > 0 forward, < 0 backward
  void keyframeRequested();
  void interpolateRequested();
  void mergeRequested();
  void splitRequested();
  void deleteRequested();
  void lockShapeRequested();
  void smoothRequested();
  void exportRequested();

 private:
  const Session& session_;
  std::vector<TrackInfo> tracks_;
  std::optional<TrackInfo> selected_;
  QLabel* summary_ = nullptr;
  QPushButton* load_all_ = nullptr;
  QTableWidget* table_ = nullptr;
  TrackStrip* strip_ = nullptr;
  QCheckBox* follow_ = nullptr;
  QSpinBox* count_ = nullptr;
  bool filling_ = false;  // rows being filled: selection changes are not the user's
};

}  // namespace hmr::studio

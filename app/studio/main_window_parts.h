#pragma once
// What the main window's source files share (private to app/studio): the Qt headers they use,
// string and path conversions, the person table's columns and the menu-entry helper.
#include <fmt/format.h>

#include <QApplication>
#include <QCloseEvent>
#include <QDockWidget>
#include <QFileDialog>
#include <QFileInfo>
#include <QHBoxLayout>
#include <QHeaderView>
#include <QLabel>
#include <QLineEdit>
#include <QMenuBar>
#include <QMessageBox>
#include <QMimeData>
#include <QPointer>
#include <QProgressBar>
#include <QPushButton>
#include <QSettings>
#include <QSlider>
#include <QSplitter>
#include <QStatusBar>
#include <QTabBar>
#include <QTableWidget>
#include <QTimer>
#include <QToolBar>
#include <QVBoxLayout>
#include <QtConcurrent/QtConcurrentRun>
#include <utility>

#include "failure_panel.h"
#include "hmr/core/error.h"
#include "hmr/core/log.h"
#include "hmr/io/json_file.h"
#include "hmr/io/mesh_io.h"
#include "render_view.h"
#include "table_items.h"

namespace hmr::studio {

inline QString q(const std::string& s) {
  return QString::fromStdString(s);
}
inline std::filesystem::path p(const QString& s) {
  return std::filesystem::path(s.toStdString());
}

enum Column {
  kId,
  kPoints,
  kDistance,
  kEngine,
  kCost,
  kScore,
  kMpere,
  kMpjpe,
  kMpvpe,
  kEdited,
  kColumns
};

// A menu entry with a shortcut (Qt 5's addAction takes the shortcut last).
template <class C, class F>
QAction* addItem(QMenu* menu, const QString& text, const QKeySequence& key, C* context, F f) {
  QAction* a = menu->addAction(text);
  a->setShortcut(key);
  QObject::connect(a, &QAction::triggered, context, f);
  return a;
}

}  // namespace hmr::studio

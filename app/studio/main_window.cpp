#include "main_window.h"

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

#include "hmr/core/error.h"
#include "hmr/core/log.h"
#include "hmr/io/json_file.h"
#include "hmr/io/mesh_io.h"
#include "failure_panel.h"
#include "render_view.h"
#include "table_items.h"

namespace hmr::studio {
namespace {

QString q(const std::string& s) { return QString::fromStdString(s); }
std::filesystem::path p(const QString& s) { return std::filesystem::path(s.toStdString()); }

enum Column { kId, kPoints, kDistance, kEngine, kCost, kScore, kMpere, kMpjpe, kMpvpe, kEdited, kColumns };

// A menu entry with a shortcut (Qt 5's addAction takes the shortcut last).
template <class C, class F>
QAction* addItem(QMenu* menu, const QString& text, const QKeySequence& key, C* context, F f) {
  QAction* a = menu->addAction(text);
  a->setShortcut(key);
  QObject::connect(a, &QAction::triggered, context, f);
  return a;
}

}  // namespace

MainWindow::MainWindow(std::shared_ptr<Document> document, std::filesystem::path recovery_file,
                       QWidget* parent)
    : QMainWindow(parent), doc_(std::move(document)), recovery_(std::move(recovery_file)),
      session_(std::make_unique<Session>(doc_)) {
  // Refit results reach the GUI thread through the event loop.
  session_->on_work = [this] {
    QMetaObject::invokeMethod(this, [this] { session_->pump(); }, Qt::QueuedConnection);
  };
  session_->on_change = [this](const SessionChange& c) { onSessionChange(c); };
  scene_layers_.colour = widgets::ColourMode::kSegment;
  scene_layers_.point_size = widgets::kScenePointSize;
  person_layers_.colour = widgets::ColourMode::kSolid;
  person_layers_.point_size = widgets::kPersonPointSize;
  person_layers_.mesh_opacity = 0.55;
  person_layers_.mpere_colours = true;
  person_layers_.skeletons = true;
  person_layers_.boxes = false;
  person_layers_.labels = false;
  buildUi();
  buildMenus();
  setAcceptDrops(true);
  autosave_timer_ = new QTimer(this);
  autosave_timer_->setInterval(60 * 1000);
  connect(autosave_timer_, &QTimer::timeout, this, &MainWindow::autosave);
  autosave_timer_->start();
  play_timer_ = new QTimer(this);
  play_timer_->setInterval(100);  // the sensor rate, 10 Hz
  connect(play_timer_, &QTimer::timeout, this, [this] {
    if (loading_ || doc_->frameCount() == 0) return;
    goToFrame((frame_ + 1) % doc_->frameCount());
  });
  QSettings settings;
  restoreGeometry(settings.value("window/geometry").toByteArray());
  restoreState(settings.value("window/state").toByteArray());
  updateTitle();
}

MainWindow::~MainWindow() {
  if (load_all_cancel_) load_all_cancel_->cancel();
  load_all_.waitForFinished();
  if (load_cancel_) load_cancel_->cancel();
  if (load_watcher_) load_watcher_->waitForFinished();
  session_->on_change = nullptr;
  session_.reset();  // stops the refit worker before the window goes
}

void MainWindow::buildUi() {
  scene_view_ = new RenderView;
  person_view_ = new RenderView;
  scene_view_->setObjectName("sceneView");
  person_view_->setObjectName("personView");
  auto* split = new QSplitter(Qt::Horizontal);
  split->addWidget(scene_view_);
  split->addWidget(person_view_);
  split->setStretchFactor(0, 3);
  split->setStretchFactor(1, 2);
  setCentralWidget(split);
  connect(scene_view_, &RenderView::clicked, this, &MainWindow::onSceneClicked);
  person_view_->grab = [this](int panel, QPointF pixel) { return grabJoint(panel, pixel); };
  person_view_->onDrag = [this](int panel, QPointF pixel) {
    const widgets::Renderer* r = person_view_->renderer();
    if (r == nullptr || drag_joint_ < 0) return;
    dragJointTo(r->fromPixel(panel, {pixel.x(), pixel.y()}, drag_reference_));
  };
  person_view_->onRelease = [this] { endJointDrag(); };
  // The joint under the cursor, named in the status bar (the names on the mesh overlap).
  person_view_->setMouseTracking(true);
  person_view_->onHover = [this](int panel, QPointF pixel) {
    const int joint = jointAt(panel, pixel);
    if (joint == hover_joint_) return;
    hover_joint_ = joint;
    const StudioPerson* sp = current();
    if (joint < 0 || sp == nullptr) return;
    const bool set = sp->user_set[static_cast<std::size_t>(joint)];
    status_->setText(q(fmt::format("{}{}: drag to correct{}", kSmplJointNames[static_cast<std::size_t>(joint)],
                                   set ? " (corrected)" : "", set ? ", right click to reset" : "")));
  };
  // A right click on a joint the user set resets it (the body's own joint again, and a refit).
  connect(person_view_, &RenderView::rightClicked, this, [this](int panel, QPointF pixel) {
    const int joint = jointAt(panel, pixel);
    if (joint >= 0) resetJoint(joint);
  });

  // The person table, with a filter.
  auto* dock = new QDockWidget("Persons", this);
  dock->setObjectName("personsDock");
  auto* box = new QWidget;
  auto* layout = new QVBoxLayout(box);
  layout->setContentsMargins(2, 2, 2, 2);
  filter_ = new QLineEdit;
  filter_->setPlaceholderText("Filter (id, engine, 'edited', 'deleted', ...)");
  table_ = new QTableWidget(0, kColumns);
  table_->setObjectName("personTable");
  table_->setHorizontalHeaderLabels({"id", "points", "dist m", "engine", "fit cost", "score",
                                     "MPERE", "MPJPE cm", "MPVPE cm", "state"});
  table_->setSelectionBehavior(QAbstractItemView::SelectRows);
  table_->setSelectionMode(QAbstractItemView::SingleSelection);
  table_->setSortingEnabled(true);
  table_->verticalHeader()->hide();
  table_->horizontalHeader()->setStretchLastSection(true);
  const std::array<const char*, kColumns> tips = {
      "The person's id in this frame",
      "LiDAR points on the person (the crop the engine saw)",
      "Distance from the sensor, metres",
      "The engine that proposed the body (corrections refit from it)",
      "The last fit's final cost (0: the engine's body, not refitted)",
      "Evidence that this is a person, 0..1 (verifier times the share of points the body explains)",
      "Mean per-edge relative error of the mesh: against the ground truth where the frame has it, "
      "else against the body's own rest pose",
      "Mean joint error against the ground truth, cm (15 evaluation joints)",
      "Mean vertex error against the ground truth, cm",
      "edited / added / deleted"};
  for (int c = 0; c < kColumns; ++c)
    table_->horizontalHeaderItem(c)->setToolTip(tips[static_cast<std::size_t>(c)]);
  table_->horizontalHeader()->setMinimumSectionSize(60);
  layout->addWidget(filter_);
  layout->addWidget(table_);
  dock->setWidget(box);
  addDockWidget(Qt::BottomDockWidgetArea, dock);
  connect(filter_, &QLineEdit::textChanged, this, [this] { refreshTable(); });
  connect(table_, &QTableWidget::itemSelectionChanged, this, [this] {
    const auto rows = table_->selectionModel()->selectedRows();
    if (rows.empty()) return;
    const int index = table_->item(rows.front().row(), kId)->data(Qt::UserRole).toInt();
    if (index != person_) selectPerson(index);
  });

  // The failure panel, beside the person table.
  auto* fdock = new QDockWidget("Failures", this);
  fdock->setObjectName("failuresDock");
  failures_ = new FailurePanel(*doc_);
  fdock->setWidget(failures_);
  addDockWidget(Qt::BottomDockWidgetArea, fdock);
  tabifyDockWidget(dock, fdock);
  dock->raise();
  dock->setToolTip("Every person of the frame shown; select a row to focus the views");
  fdock->setToolTip("Every person of the loaded frames, worst MPERE first; MPERE against points per person");
  for (QTabBar* tabs : findChildren<QTabBar*>()) {  // the docks' tabs
    for (int t = 0; t < tabs->count(); ++t)
      tabs->setTabToolTip(t, tabs->tabText(t) == "Failures" ? fdock->toolTip() : dock->toolTip());
  }
  failure_timer_ = new QTimer(this);
  failure_timer_->setSingleShot(true);
  failure_timer_->setInterval(200);
  connect(failure_timer_, &QTimer::timeout, this, [this] { failures_->refresh(); failures_->showPerson(frame_, person_); });
  connect(failures_, &FailurePanel::personActivated, this, [this](std::size_t f, int person) {
    goToFrame(f);
    if (doc_->isLoaded(f)) selectPerson(person);
  });
  connect(failures_, &FailurePanel::loadAllRequested, this, &MainWindow::loadAllFrames);

  // The timeline.
  auto* bar = new QToolBar("Timeline", this);
  bar->setObjectName("timeline");
  timeline_ = new QSlider(Qt::Horizontal);
  timeline_->setMinimum(0);
  timeline_->setMaximum(0);
  frame_label_ = new QLabel("no frame");
  bar->addWidget(frame_label_);
  bar->addWidget(timeline_);
  addToolBar(Qt::BottomToolBarArea, bar);
  connect(timeline_, &QSlider::valueChanged, this, [this](int v) {
    if (static_cast<std::size_t>(v) != frame_) goToFrame(static_cast<std::size_t>(v));
  });

  // The coarse-to-fine hierarchy: the stored levels of the current mesh.
  auto* levels = new QToolBar("Mesh level", this);
  levels->setObjectName("meshLevel");
  level_label_ = new QLabel("mesh level 0 (full)");
  level_slider_ = new QSlider(Qt::Horizontal);
  level_slider_->setObjectName("levelSlider");
  level_slider_->setToolTip(
      "Mesh level of the stored vertex hierarchy: 0 is the full mesh, higher levels are coarser "
      "(each with its own edge errors)");
  level_slider_->setRange(0, std::max(0, doc_->model().data().hierarchy.numLevels() - 1));
  level_slider_->setMaximumWidth(200);
  levels->addWidget(level_label_);
  levels->addWidget(level_slider_);
  addToolBar(Qt::TopToolBarArea, levels);
  connect(level_slider_, &QSlider::valueChanged, this, [this](int l) {
    level_ = l;
    const auto& h = doc_->model().data().hierarchy;
    level_label_->setText(q(l == 0 ? std::string("mesh level 0 (full)")
                                   : fmt::format("mesh level {} ({} vertices)", l, h.level(l).num_vertices)));
    const int keep = person_;
    rebuildScene();
    selectPerson(keep);
  });

  progress_ = new QProgressBar;
  progress_->setMaximumWidth(220);
  progress_->hide();
  cancel_ = new QPushButton("Cancel");
  cancel_->hide();
  status_ = new QLabel;
  statusBar()->addWidget(status_, 1);
  statusBar()->addPermanentWidget(progress_);
  statusBar()->addPermanentWidget(cancel_);
  connect(cancel_, &QPushButton::clicked, this, [this] {
    if (load_cancel_) load_cancel_->cancel();
  });
  resize(1280, 800);
}

void MainWindow::buildMenus() {
  QMenu* file = menuBar()->addMenu("&File");
  addItem(file, "&Open scene...", QKeySequence::Open, this, [this] {
    const QString f = QFileDialog::getOpenFileName(this, "Open a frame (a sequence: any file in it)");
    if (f.isEmpty() || !confirmDiscard()) return;
    const QString results = QFileDialog::getExistingDirectory(this, "Results folder of hmr run (cancel: none)");
    openInput(p(f), p(results));
  });
  addItem(file, "Open &folder...", QKeySequence("Ctrl+Shift+O"), this, [this] {
    const QString d = QFileDialog::getExistingDirectory(this, "Open a sequence or dataset folder");
    if (d.isEmpty() || !confirmDiscard()) return;
    const QString results = QFileDialog::getExistingDirectory(this, "Results folder of hmr run (cancel: none)");
    openInput(p(d), p(results));
  });
  addItem(file, "Open &project...", QKeySequence("Ctrl+Alt+O"), this, [this] {
    const QString f = QFileDialog::getOpenFileName(this, "Open an annotation project", {}, "Projects (*.json)");
    if (!f.isEmpty() && confirmDiscard()) openProject(p(f));
  });
  recent_menu_ = file->addMenu("Open &recent");
  updateRecentMenu();
  file->addSeparator();
  addItem(file, "&Save project", QKeySequence::Save, this, [this] {
    std::filesystem::path path = doc_->projectPath();
    if (path.empty()) path = p(QFileDialog::getSaveFileName(this, "Save project", "annotation.json", "Projects (*.json)"));
    if (!path.empty()) saveProject(path);
  });
  addItem(file, "Save project &as...", QKeySequence::SaveAs, this, [this] {
    const QString f = QFileDialog::getSaveFileName(this, "Save project", "annotation.json", "Projects (*.json)");
    if (!f.isEmpty()) saveProject(p(f));
  });
  file->addSeparator();
  addItem(file, "&Export selected person...", QKeySequence("Ctrl+E"), this, &MainWindow::exportSelected);
  addItem(file, "Export &all persons...", QKeySequence("Ctrl+Shift+E"), this, &MainWindow::exportAll);
  addItem(file, "Screens&hot...", QKeySequence("F12"), this, [this] {
    const QString f = QFileDialog::getSaveFileName(this, "Screenshot", "studio.png", "PNG (*.png)");
    if (!f.isEmpty()) saveScreenshot(p(f));
  });
  addItem(file, "Save scene &view image...", QKeySequence("Shift+F12"), this, [this] {
    const QString f = QFileDialog::getSaveFileName(this, "Scene view", "scene_view.png", "PNG (*.png)");
    if (!f.isEmpty()) saveScreenshot(p(f), scene_view_);
  });
  addItem(file, "Save &person views image...", QKeySequence("Ctrl+F12"), this, [this] {
    const QString f = QFileDialog::getSaveFileName(this, "Person views", "person_views.png", "PNG (*.png)");
    if (!f.isEmpty()) saveScreenshot(p(f), person_view_);
  });
  file->addSeparator();
  addItem(file, "&Quit", QKeySequence::Quit, this, &QWidget::close);

  QMenu* edit = menuBar()->addMenu("&Edit");
  undo_action_ = addItem(edit, "&Undo", QKeySequence::Undo, this, &MainWindow::undo);
  redo_action_ = addItem(edit, "&Redo", QKeySequence::Redo, this, &MainWindow::redo);
  redo_action_->setShortcuts({QKeySequence::Redo, QKeySequence("Ctrl+Y")});
  updateUndoActions();
  edit->addSeparator();
  addItem(edit, "Re&fit person", QKeySequence("Ctrl+R"), this, &MainWindow::refitSelected);
  addItem(edit, "&Delete person (not a person)", QKeySequence::Delete, this, &MainWindow::deleteSelected);
  addItem(edit, "Reset all &joints", QKeySequence("Ctrl+Shift+J"), this, &MainWindow::resetAllJoints);

  QMenu* view = menuBar()->addMenu("&View");
  QMenu* colour = view->addMenu("Point &colour");
  for (const char* name : {"height", "intensity", "range", "segment", "confidence"}) {
    colour->addAction(name, this, [this, name] {
      scene_layers_.colour = widgets::colourModeFromName(name);
      rebuildScene();
    });
  }
  addItem(view, "Points &larger", QKeySequence("Ctrl+="), this, [this] {
    scene_layers_.point_size = std::min(10.0f, scene_layers_.point_size + 1);
    rebuildScene();
  });
  addItem(view, "Points &smaller", QKeySequence("Ctrl+-"), this, [this] {
    scene_layers_.point_size = std::max(1.0f, scene_layers_.point_size - 1);
    rebuildScene();
  });
  auto toggle = [&](const char* text, bool* flag, const char* key) {
    QAction* a = view->addAction(text);
    a->setCheckable(true);
    a->setChecked(*flag);
    if (key) a->setShortcut(QKeySequence(key));
    connect(a, &QAction::toggled, this, [this, flag](bool on) {
      *flag = on;
      rebuildScene();
    });
    return a;
  };
  ground_action_ = toggle("&Ground", &scene_layers_.ground, "G");
  mpere_action_ = toggle("&MPERE colours (faces)", &person_layers_.mpere_colours, "M");
  toggle("MPERE on &edges", &person_layers_.mpere_edges, "E");
  wire_action_ = toggle("&Wireframe", &person_layers_.wireframe, "W");
  names_action_ = toggle("Joint &names", &person_layers_.joint_names, "N");
  addItem(view, "Mesh &opacity 30/55/100%", QKeySequence("O"), this, [this] {
    person_layers_.mesh_opacity = person_layers_.mesh_opacity > 0.9 ? 0.3 : person_layers_.mesh_opacity < 0.4 ? 0.55 : 1.0;
    rebuildScene();
  });
  addItem(view, "&Reset cameras", QKeySequence("Home"), this, [this] {
    scene_view_->resetCamera();
    person_view_->resetCamera();
  });

  QMenu* go = menuBar()->addMenu("&Go");
  addItem(go, "&Next frame", QKeySequence("PgDown"), this, [this] {
    if (frame_ + 1 < doc_->frameCount()) goToFrame(frame_ + 1);
  });
  addItem(go, "&Previous frame", QKeySequence("PgUp"), this, [this] {
    if (frame_ > 0) goToFrame(frame_ - 1);
  });
  addItem(go, "Next &person", QKeySequence("]"), this, [this] {
    if (!doc_->isLoaded(frame_)) return;
    const int n = static_cast<int>(doc_->frame(frame_).persons.size());
    if (n > 0) selectPerson((person_ + 1) % n);
  });
  addItem(go, "Previous p&erson", QKeySequence("["), this, [this] {
    if (!doc_->isLoaded(frame_)) return;
    const int n = static_cast<int>(doc_->frame(frame_).persons.size());
    if (n > 0) selectPerson((person_ + n - 1) % n);
  });
  addItem(go, "Play / &pause (10 Hz)", QKeySequence("Space"), this, [this] {
    if (play_timer_->isActive()) play_timer_->stop(); else play_timer_->start();
  });

  QMenu* help = menuBar()->addMenu("&Help");
  help->addAction("&About HMR Studio", this, &MainWindow::showAbout);
}

// ---- opening and saving ----

bool MainWindow::openInput(const std::filesystem::path& input, const std::filesystem::path& results) {
  try {
    doc_->open(input, results);
  } catch (const std::exception& e) {
    showError("Cannot open", q(e.what()));
    return false;
  }
  showOpened(input);
  return true;
}

bool MainWindow::openProject(const std::filesystem::path& path) {
  try {
    doc_->loadProject(path);
  } catch (const std::exception& e) {
    showError("Cannot open project", q(e.what()));
    return false;
  }
  showOpened(path);
  return true;
}

bool MainWindow::openRecovery(const std::filesystem::path& path) {
  if (!openProject(path)) return false;
  doc_->forgetProjectPath();
  session_->markRestored();
  doc_->setModified();
  status_->setText("restored the unsaved corrections (not saved yet)");
  updateTitle();
  return true;
}

// After a successful open: a fresh undo history, the timeline over the new frames, frame 0.
void MainWindow::showOpened(const std::filesystem::path& recent) {
  session_->reset();
  updateUndoActions();
  addRecent(q(recent.string()));
  timeline_->blockSignals(true);
  timeline_->setMaximum(static_cast<int>(doc_->frameCount()) - 1);
  timeline_->setValue(0);
  timeline_->blockSignals(false);
  frame_ = 0;
  person_ = -1;
  goToFrame(0);
}

bool MainWindow::saveProject(const std::filesystem::path& path) {
  try {
    doc_->saveProject(path);
  } catch (const std::exception& e) {
    showError("Cannot save", q(e.what()));
    return false;
  }
  session_->markSaved();
  std::error_code ec;
  if (!recovery_.empty() && !std::filesystem::equivalent(recovery_, path, ec))
    std::filesystem::remove(recovery_, ec);
  addRecent(q(path.string()));
  status_->setText(q(fmt::format("saved {}", path.string())));
  updateTitle();
  return true;
}

void MainWindow::autosave() {
  if (recovery_.empty() || !session_->modified()) return;
  try {
    writeJsonFile(recovery_, doc_->projectJson(std::filesystem::absolute(recovery_).parent_path()));
    status_->setText("autosaved");
  } catch (const std::exception& e) {
    logger().warn("autosave: {}", e.what());
  }
}

bool MainWindow::saveScreenshot(const std::filesystem::path& path, RenderView* view) {
  const QImage scene = scene_view_->image(), person = person_view_->image();
  const QImage image = view == scene_view_ ? scene : view == person_view_ ? person : grab().toImage();
  const std::filesystem::path temp = path.string() + ".tmp.png";
  if (!image.save(q(temp.string()), "PNG")) {
    showError("Screenshot", q("cannot write " + path.string()));
    return false;
  }
  std::error_code ec;
  std::filesystem::rename(temp, path, ec);
  if (ec) {
    showError("Screenshot", q(fmt::format("cannot write {}: {}", path.string(), ec.message())));
    return false;
  }
  return true;
}

void MainWindow::showError(const QString& title, const QString& message) {
  last_error_ = message.toStdString();
  status_->setText(title + ": " + message);
  if (interactive_) QMessageBox::warning(this, title, message);
}

bool MainWindow::confirmDiscard() {
  if (!session_->modified()) return true;
  if (!interactive_) {  // no one to ask: the corrections stay in the recovery file
    session_->waitIdle();
    autosave();
    return true;
  }
  const auto answer = QMessageBox::question(
      this, "Unsaved changes", "Save the corrections before closing them?",
      QMessageBox::Save | QMessageBox::Discard | QMessageBox::Cancel, QMessageBox::Save);
  if (answer == QMessageBox::Cancel) return false;
  if (answer == QMessageBox::Save) {
    std::filesystem::path path = doc_->projectPath();
    if (path.empty())
      path = p(QFileDialog::getSaveFileName(this, "Save project", "annotation.json", "Projects (*.json)"));
    return !path.empty() && saveProject(path);
  }
  std::error_code ec;  // discarded on purpose: the recovery file goes too
  if (!recovery_.empty()) std::filesystem::remove(recovery_, ec);
  session_->markSaved();
  return true;
}

void MainWindow::closeEvent(QCloseEvent* e) {
  if (!confirmDiscard()) {
    e->ignore();
    return;
  }
  QSettings settings;
  settings.setValue("window/geometry", saveGeometry());
  settings.setValue("window/state", saveState());
  std::error_code ec;
  if (!recovery_.empty() && !session_->modified()) std::filesystem::remove(recovery_, ec);
  e->accept();
}

void MainWindow::dragEnterEvent(QDragEnterEvent* e) {
  if (e->mimeData()->hasUrls()) e->acceptProposedAction();
}

void MainWindow::dropEvent(QDropEvent* e) {
  const auto urls = e->mimeData()->urls();
  if (urls.empty() || !confirmDiscard()) return;
  const std::filesystem::path path = p(urls.front().toLocalFile());
  if (path.extension() == ".json") {
    try {
      if (readJsonFile(path).value("format", std::string()) == "hmr-studio-project") {
        openProject(path);
        return;
      }
    } catch (const std::exception&) {
    }
  }
  openInput(path, {});
}

void MainWindow::addRecent(const QString& path) {
  QSettings settings;
  QStringList recent = settings.value("recent").toStringList();
  recent.removeAll(path);
  recent.prepend(path);
  while (recent.size() > 8) recent.removeLast();
  settings.setValue("recent", recent);
  updateRecentMenu();
}

void MainWindow::updateRecentMenu() {
  recent_menu_->clear();
  for (const QString& f : QSettings().value("recent").toStringList()) {
    recent_menu_->addAction(f, this, [this, f] {
      if (!confirmDiscard()) return;
      const std::filesystem::path path = p(f);
      if (path.extension() == ".json") openProject(path); else openInput(path, {});
    });
  }
}

void MainWindow::updateTitle() {
  QString title = "HMR Studio";
  if (!doc_->input().empty()) title += " - " + q(doc_->input().filename().string());
  if (session_->modified()) title += " *";
  setWindowTitle(title);
}

// ---- frames ----

bool MainWindow::busy() const { return loading_ || session_->refitsPending(); }

void MainWindow::startJob(const QString& what) {
  status_->setText(what);
  progress_->setRange(0, 0);
  progress_->show();
  cancel_->show();
}

void MainWindow::endJob() {
  progress_->hide();
  cancel_->hide();
}

void MainWindow::goToFrame(std::size_t index) {
  if (index >= doc_->frameCount()) return;
  frame_ = index;
  session_->setFrame(index);
  timeline_->blockSignals(true);
  timeline_->setValue(static_cast<int>(index));
  timeline_->blockSignals(false);
  frame_label_->setText(q(fmt::format("frame {} / {}  {}", index + 1, doc_->frameCount(), doc_->frameRef(index).id)));
  if (doc_->isLoaded(index)) {
    person_ = -1;
    rebuildScene();
    // The status bar describes the frame shown (not a refit or a person of the last one).
    status_->setText(q(fmt::format("frame {}: {} persons", doc_->frameRef(index).id,
                                   doc_->frame(index).persons.size())));
    emit frameReady(index);
    return;
  }
  if (loading_) {  // a newer request: cancel the running one, load this one after it
    if (load_cancel_) load_cancel_->cancel();
    return;
  }
  loading_ = true;
  loading_frame_ = index;
  load_cancel_ = std::make_shared<CancelToken>();
  startJob(q(fmt::format("{} frame {}", doc_->hasCachedResult(index) ? "reading" : "reconstructing",
                         doc_->frameRef(index).id)));
  auto token = load_cancel_;
  QPointer<QProgressBar> bar = progress_;
  std::shared_ptr<const Document> doc = doc_;
  load_watcher_ = std::make_unique<QFutureWatcher<StudioFrame>>();
  connect(load_watcher_.get(), &QFutureWatcher<StudioFrame>::finished, this, [this] {
    loading_ = false;
    endJob();
    StudioFrame f;
    try {
      f = load_watcher_->result();
    } catch (const QUnhandledException&) {
      status_->setText("loading failed");
    } catch (const std::exception& e) {
      status_->setText(q(e.what()));
    }
    if (f.loaded) {
      doc_->install(loading_frame_, std::move(f));
      status_->setText(q(fmt::format("frame {}: {} persons", doc_->frameRef(loading_frame_).id,
                                     doc_->frame(loading_frame_).persons.size())));
    } else if (!status_->text().startsWith("loading failed")) {
      status_->setText("cancelled");
    }
    if (frame_ != loading_frame_) {
      goToFrame(frame_);
    } else if (doc_->isLoaded(frame_)) {
      person_ = -1;
      rebuildScene();
      emit frameReady(frame_);
    }
  });
  load_watcher_->setFuture(QtConcurrent::run([doc, index, token, bar]() -> StudioFrame {
    Control control(nullptr, token.get(), [bar](const Progress& pr) {
      QMetaObject::invokeMethod(bar, [bar, pr] {
        if (!bar) return;
        bar->setRange(0, static_cast<int>(pr.total));
        bar->setValue(static_cast<int>(pr.done));
      }, Qt::QueuedConnection);
      return true;
    });
    try {
      StudioFrame f = doc->loadFrame(index, control);
      if (token->cancelled()) return {};
      return f;
    } catch (const std::exception& e) {
      logger().error("studio: frame {}: {}", index, e.what());
      throw;
    }
  }));
}

StudioPerson* MainWindow::current() {
  return const_cast<StudioPerson*>(std::as_const(*this).current());
}

const StudioPerson* MainWindow::current() const {
  if (!doc_->isLoaded(frame_) || person_ < 0) return nullptr;
  const auto& persons = doc_->frame(frame_).persons;
  return static_cast<std::size_t>(person_) < persons.size() ? &persons[static_cast<std::size_t>(person_)] : nullptr;
}

int MainWindow::sceneIndex(int person) const {
  for (std::size_t k = 0; k < scene_to_doc_.size(); ++k) {
    if (scene_to_doc_[k] == person) return static_cast<int>(k);
  }
  return -1;
}

void MainWindow::rebuildScene() {
  scene_ = {};
  scene_to_doc_.clear();
  if (doc_->frameCount() > 0 && doc_->isLoaded(frame_)) {
    const StudioFrame& f = doc_->frame(frame_);
    scene_.cloud = f.frame.cloud;
    scene_.is_ground = f.ground.is_ground;
    scene_.faces = doc_->model().data().faces;
    scene_.point_owner.assign(scene_.cloud.size(), -1);
    for (std::size_t i = 0; i < f.persons.size(); ++i) {
      if (f.persons[i].deleted) continue;
      scene_to_doc_.push_back(static_cast<int>(i));
      scene_.persons.emplace_back();
      updateSceneLayer(static_cast<int>(i));
    }
  }
  std::vector<widgets::Panel> panels = widgets::scenePanels(scene_, scene_layers_);
  for (widgets::Panel& panel : panels) {
    panel.highlight = sceneIndex(person_);
    panel.caption = doc_->frameCount() ? fmt::format("{}: {} persons", doc_->frameRef(frame_).id, scene_.persons.size()) : "";
  }
  scene_view_->setScene(&scene_);
  scene_view_->setPanels(std::move(panels));
  refreshPersonView();
  refreshTable();
  updateTitle();
  scheduleFailureRefresh();
}

void MainWindow::updateSceneLayer(int person, bool reassign) {
  const int k = sceneIndex(person);
  if (k < 0) return;
  const StudioFrame& f = doc_->frame(frame_);
  const StudioPerson& sp = f.persons[static_cast<std::size_t>(person)];
  widgets::PersonLayer layer = widgets::personLayer(sp.result, f.frame.persons, doc_->model(), level_);
  for (int j = 0; j < kNumJoints; ++j) {
    if (sp.user_set[static_cast<std::size_t>(j)]) layer.markers.push_back(sp.keypoints.row(j).transpose());
  }
  widgets::PersonLayer& slot = scene_.persons[static_cast<std::size_t>(k)];
  if (!reassign) layer.points = std::move(slot.points);  // the box did not change
  slot = std::move(layer);
  if (reassign) widgets::assignPoints(scene_, static_cast<std::size_t>(k));
}

void MainWindow::refreshPersonView() {
  const int k = sceneIndex(person_);
  if (k < 0) {
    person_view_->setScene(nullptr);
    return;
  }
  std::vector<widgets::Panel> panels = widgets::mperePanels(scene_, static_cast<std::size_t>(k), person_layers_);
  for (widgets::Panel& panel : panels) {
    panel.layers = person_layers_;
    panel.layers.skeletons = true;
  }
  // Linked views: the side view keeps 90 degrees from the front view (shared orbit).
  person_view_->setScene(&scene_);
  person_view_->setPanels(std::move(panels));
}

void MainWindow::refreshTable() {
  table_->blockSignals(true);
  table_->setSortingEnabled(false);
  table_->setRowCount(0);
  const QString filter = filter_->text().trimmed();
  if (doc_->frameCount() > 0 && doc_->isLoaded(frame_)) {
    const auto& persons = doc_->frame(frame_).persons;
    for (std::size_t i = 0; i < persons.size(); ++i) {
      const StudioPerson& sp = persons[i];
      const PersonResult& r = sp.result;
      const int k = sceneIndex(static_cast<int>(i));
      const widgets::PersonMetrics* m = k >= 0 ? &scene_.persons[static_cast<std::size_t>(k)].metrics : nullptr;
      const QString state = sp.deleted ? "deleted" : sp.added ? (sp.edited ? "added, edited" : "added")
                                                              : (sp.edited ? "edited" : "");
      const QString engine = q(r.engine.empty() ? "-" : r.engine);
      if (!filter.isEmpty() && !QString::number(r.id).contains(filter) && !engine.contains(filter, Qt::CaseInsensitive) &&
          !state.contains(filter, Qt::CaseInsensitive))
        continue;
      const int row = table_->rowCount();
      table_->insertRow(row);
      auto* id = new QTableWidgetItem;
      id->setData(Qt::DisplayRole, r.id);
      id->setData(Qt::UserRole, static_cast<int>(i));
      id->setFlags(id->flags() & ~Qt::ItemIsEditable);
      table_->setItem(row, kId, id);
      table_->setItem(row, kPoints, numberItem(r.num_points, 0));
      table_->setItem(row, kDistance, numberItem(r.distance, 1));
      table_->setItem(row, kEngine, textItem(engine));
      table_->setItem(row, kCost, numberItem(r.fit.final_cost, 3));
      table_->setItem(row, kScore, numberItem(r.person_score, 2));
      const double mpere = m ? (m->has_truth ? m->mpere : m->self_mpere) : 0;
      table_->setItem(row, kMpere, numberItem(mpere, 3));
      table_->setItem(row, kMpjpe, m && m->has_truth ? numberItem(100 * m->mpjpe, 1) : textItem("-"));
      table_->setItem(row, kMpvpe, m && m->has_truth ? numberItem(100 * m->mpvpe, 1) : textItem("-"));
      table_->setItem(row, kEdited, textItem(state));
      if (static_cast<int>(i) == person_) table_->selectRow(row);
    }
  }
  table_->setSortingEnabled(true);
  table_->blockSignals(false);
}

void MainWindow::selectPerson(int index) {
  person_ = index;
  const StudioPerson* selected = current();
  session_->select(selected != nullptr ? selected->result.id : -1);
  const int k = sceneIndex(index);
  for (widgets::Panel& panel : scene_view_->panels()) panel.highlight = k;
  scene_view_->refresh();
  refreshPersonView();
  refreshTable();
  if (!failure_timer_->isActive()) failures_->showPerson(frame_, person_);
  if (const StudioPerson* sp = current()) {
    status_->setText(q(fmt::format("person {}: {} points, {:.1f} m{}", sp->result.id, sp->result.num_points,
                                   sp->result.distance, sp->deleted ? " (deleted)" : "")));
  }
}

void MainWindow::onSceneClicked(int panel, QPointF pixel, Qt::KeyboardModifiers modifiers) {
  const widgets::Renderer* r = scene_view_->renderer();
  if (r == nullptr || panel < 0 || !doc_->isLoaded(frame_)) return;
  const int best_point = widgets::pickPoint(*r, panel, scene_, {pixel.x(), pixel.y()});
  if (best_point < 0) return;
  const int owner = scene_.point_owner[static_cast<std::size_t>(best_point)];
  if (modifiers & Qt::ShiftModifier) {  // adding is always explicit
    addPersonAt(scene_.cloud.points[static_cast<std::size_t>(best_point)].cast<double>());
    return;
  }
  if (owner >= 0) {
    selectPerson(scene_to_doc_[static_cast<std::size_t>(owner)]);
    return;
  }
  selectPerson(-1);
  status_->setText("no person there (Shift+click adds one)");
}

// ---- edits (the session holds them; the window shows what changed) ----

std::optional<PersonKey> MainWindow::currentKey() const {
  const StudioPerson* sp = current();
  if (sp == nullptr) return std::nullopt;
  return PersonKey{frame_, sp->result.id};
}

void MainWindow::updateUndoActions() {
  if (undo_action_ == nullptr) return;
  undo_action_->setEnabled(session_->canUndo() || session_->dragging());
  redo_action_->setEnabled(session_->canRedo());
  undo_action_->setText(session_->canUndo() ? q("&Undo " + session_->undoText()) : QString("&Undo"));
  redo_action_->setText(session_->canRedo() ? q("&Redo " + session_->redoText()) : QString("&Redo"));
}

void MainWindow::onSessionChange(const SessionChange& c) {
  updateUndoActions();
  updateTitle();
  if (c.key.frame != frame_ || !doc_->isLoaded(frame_)) return;  // shown when its frame is
  const int index = session_->index(c.key);
  if (c.body && c.drag) {
    ++drag_refits_;
    drag_last_refit_ = std::chrono::steady_clock::now();
    const double s = std::chrono::duration<double>(drag_last_refit_ - drag_start_).count();
    if (s > 0) drag_rate_ = drag_refits_ / s;
    updateSceneLayer(index, false);
    person_view_->refresh();
    status_->setText(q(fmt::format("refit {:.0f} ms, {:.1f} refits/s while dragging",
                                   c.refit_seconds * 1000, drag_rate_)));
    return;
  }
  if (session_->dragging() && session_->dragKey() == c.key) {  // the dragged keypoint moved
    updateSceneLayer(index, false);
    person_view_->refresh();
    return;
  }
  // Anything else (a final refit, an edit, undo, redo, add, delete): the frame again, the
  // selection kept by id.
  person_ = session_->index({frame_, session_->selected()});
  rebuildScene();
  selectPerson(person_);
  if (c.body) {
    const StudioPerson* sp = session_->person(c.key);
    if (sp != nullptr) {
      const std::string& m = sp->result.fit.message;
      status_->setText(q(fmt::format("person {}: refit {:.0f} ms ({}{})", c.key.id, c.refit_seconds * 1000,
                                     terminationName(sp->result.fit.termination),
                                     m.starts_with(kHypothesisPrefix) ? "; " + m : std::string())));
    }
    emit refitDone();
  }
}

void MainWindow::undo() {
  const std::size_t at = session_->historyPosition();
  const std::optional<std::size_t> frame =
      session_->dragging() || at == 0 ? std::nullopt : std::optional(session_->history()[at - 1].key.frame);
  if (frame && *frame != frame_) goToFrame(*frame);
  session_->undo();
}

void MainWindow::redo() {
  const std::size_t at = session_->historyPosition();
  if (!session_->canRedo()) return;
  const std::size_t frame = session_->history()[at].key.frame;
  if (frame != frame_) goToFrame(frame);
  session_->redo();
}

void MainWindow::deleteSelected() {
  if (const auto key = currentKey()) session_->deletePerson(*key);
}

void MainWindow::addPersonAt(const Eigen::Vector3d& seed) {
  if (!doc_->isLoaded(frame_) || loading_) return;
  StudioPerson added;
  const std::size_t frame = frame_;
  try {
    startJob("reconstructing the added person");
    QApplication::setOverrideCursor(Qt::BusyCursor);
    // The worker gets its own copy of the frame: the window stays live meanwhile.
    std::shared_ptr<const Document> doc = doc_;
    auto copy = std::make_shared<const StudioFrame>(doc_->frame(frame));
    QFuture<StudioPerson> future = QtConcurrent::run([doc, copy, seed] { return doc->addPersonAt(*copy, seed); });
    while (!future.isFinished()) QApplication::processEvents(QEventLoop::AllEvents, 20);
    added = future.result();
    QApplication::restoreOverrideCursor();
    endJob();
  } catch (const std::exception& e) {
    QApplication::restoreOverrideCursor();
    endJob();
    status_->setText(q(std::string("cannot add a person there: ") + e.what()));
    return;
  }
  // A person added meanwhile (another click) took the id: take the next one.
  for (const StudioPerson& other : doc_->frame(frame).persons) added.result.id = std::max(added.result.id, other.result.id + 1);
  const int id = added.result.id;
  if (session_->addPerson(frame, std::move(added)) && frame == frame_) {
    selectPerson(session_->index({frame, id}));
  }
}

void MainWindow::moveJoint(int joint, const Eigen::Vector3d& position) {
  if (const auto key = currentKey()) session_->moveJoint(*key, joint, position);
}

void MainWindow::refitSelected() {
  if (const auto key = currentKey()) session_->refit(*key);
}

void MainWindow::resetJoint(int joint) {
  if (const auto key = currentKey()) session_->resetJoint(*key, joint);
}

void MainWindow::resetAllJoints() {
  if (const auto key = currentKey()) session_->resetAllJoints(*key);
}

int MainWindow::jointAt(int panel, QPointF pixel) const {
  const StudioPerson* sp = current();
  const widgets::Renderer* r = person_view_->renderer();
  if (sp == nullptr || r == nullptr || !sp->result.reconstructed || panel < 0) return -1;
  double best = 100;  // 10 pixels
  int joint = -1;
  for (int j = 0; j < kNumJoints; ++j) {
    const Eigen::Vector3d at = sp->user_set[static_cast<std::size_t>(j)] ? sp->keypoints.row(j).transpose()
                                                                         : sp->result.joints.row(j).transpose();
    const auto px = r->toPixel(panel, at);
    if (!px) continue;
    const double d2 = (px->x() - pixel.x()) * (px->x() - pixel.x()) + (px->y() - pixel.y()) * (px->y() - pixel.y());
    if (d2 < best) {
      best = d2;
      joint = j;
    }
  }
  return joint;
}

bool MainWindow::grabJoint(int panel, QPointF pixel) {
  const int joint = jointAt(panel, pixel);
  if (joint < 0) return false;
  beginJointDrag(joint);
  return true;
}

void MainWindow::beginJointDrag(int joint) {
  const auto key = currentKey();
  if (!key || !session_->beginDrag(*key, joint)) return;
  const StudioPerson* sp = current();
  drag_joint_ = joint;
  drag_reference_ = sp->user_set[static_cast<std::size_t>(joint)] ? sp->keypoints.row(joint).transpose()
                                                                  : sp->result.joints.row(joint).transpose();
  drag_refits_ = 0;
  drag_start_ = std::chrono::steady_clock::now();
  status_->setText(q(fmt::format("dragging {}", kSmplJointNames[static_cast<std::size_t>(joint)])));
}

void MainWindow::dragJointTo(const Eigen::Vector3d& position) {
  if (drag_joint_ < 0) return;
  drag_reference_ = position;
  session_->dragTo(position);
}

void MainWindow::endJointDrag() {
  if (drag_joint_ < 0) return;
  drag_joint_ = -1;
  session_->endDrag();
}

double MainWindow::dragRefitRate() const { return drag_rate_; }

// ---- exports ----

bool MainWindow::exportSelectedTo(const std::filesystem::path& dir) {
  const StudioPerson* sp = current();
  if (sp == nullptr || !sp->result.reconstructed) {
    showError("Export", "no reconstructed person is selected");
    return false;
  }
  try {
    exportPerson(dir, doc_->frameRef(frame_).id, *sp, doc_->model());
    status_->setText(q(fmt::format("exported person {} to {}", sp->result.id, dir.string())));
    return true;
  } catch (const std::exception& e) {
    showError("Export", q(e.what()));
    return false;
  }
}

bool MainWindow::exportAllTo(const std::filesystem::path& dir) {
  try {
    int n = 0;
    for (std::size_t i = 0; i < doc_->frameCount(); ++i) {
      if (!doc_->isLoaded(i)) continue;
      for (const StudioPerson& sp : doc_->frame(i).persons) {
        if (sp.deleted || !sp.result.reconstructed) continue;
        exportPerson(dir, doc_->frameRef(i).id, sp, doc_->model());
        ++n;
      }
    }
    exportMetricsCsv(dir / "metrics.csv", *doc_);
    status_->setText(q(fmt::format("exported {} persons and metrics.csv to {}", n, dir.string())));
    return true;
  } catch (const std::exception& e) {
    showError("Export", q(e.what()));
    return false;
  }
}

void MainWindow::exportSelected() {
  const QString dir = QFileDialog::getExistingDirectory(this, "Export the person into a folder");
  if (!dir.isEmpty()) exportSelectedTo(p(dir));
}

void MainWindow::exportAll() {
  const QString dir = QFileDialog::getExistingDirectory(this, "Export every person into a folder");
  if (!dir.isEmpty()) exportAllTo(p(dir));
}

void MainWindow::showAbout() {
  QMessageBox::about(
      this, "About HMR Studio",
      q(fmt::format("HMR Studio {}\n\nHuman meshes from single-frame LiDAR (LiDAR-HMR).\nBody model: {} "
                    "({} vertices)\nEngine: {} (frames without results, added persons); refits: "
                    "smplify-cloud from the keypoints",
                    HMR_VERSION, doc_->model().data().name, doc_->model().numVertices(),
                    engineName(doc_->options().pipeline.engine))));
}

}  // namespace hmr::studio

namespace hmr::studio {

void MainWindow::scheduleFailureRefresh() { failure_timer_->start(); }

void MainWindow::loadAllFrames() {
  if (load_all_.isRunning()) return;
  std::vector<std::size_t> todo;
  for (std::size_t i = 0; i < doc_->frameCount(); ++i) {
    if (!doc_->isLoaded(i)) todo.push_back(i);
  }
  if (todo.empty()) return;
  load_all_cancel_ = std::make_shared<CancelToken>();
  startJob(q(fmt::format("loading {} frames", todo.size())));
  progress_->setRange(0, static_cast<int>(todo.size()));
  progress_->setValue(0);
  disconnect(cancel_, &QPushButton::clicked, this, nullptr);
  connect(cancel_, &QPushButton::clicked, this, [this] {
    if (load_cancel_) load_cancel_->cancel();
    if (load_all_cancel_) load_all_cancel_->cancel();
  });
  std::shared_ptr<const Document> doc = doc_;
  auto token = load_all_cancel_;
  load_all_ = QtConcurrent::run([this, doc, todo, token] {
    for (std::size_t k = 0; k < todo.size() && !token->cancelled(); ++k) {
      auto f = std::make_shared<StudioFrame>();
      try {
        *f = doc->loadFrame(todo[k], Control(nullptr, token.get()));
      } catch (const std::exception& e) {
        logger().error("studio: frame {}: {}", doc->frameRef(todo[k]).id, e.what());
        continue;
      }
      if (token->cancelled()) break;
      const std::size_t index = todo[k];
      QMetaObject::invokeMethod(this, [this, f, index, k] {
        if (!doc_->isLoaded(index)) doc_->install(index, std::move(*f));
        progress_->setValue(static_cast<int>(k + 1));
        scheduleFailureRefresh();
        if (index == frame_) goToFrame(frame_);
      }, Qt::QueuedConnection);
    }
    QMetaObject::invokeMethod(this, [this, token] {
      if (!loading_) endJob();
      status_->setText(token->cancelled() ? "loading cancelled" : "every frame loaded");
      scheduleFailureRefresh();
    }, Qt::QueuedConnection);
  });
}

}  // namespace hmr::studio

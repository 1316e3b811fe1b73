// The studio window: building its widgets and docks, the title and the busy state.
#include "main_window.h"

#include "main_window_parts.h"

namespace hmr::studio {

MainWindow::MainWindow(std::shared_ptr<Document> document, std::filesystem::path recovery_file,
                       QWidget* parent)
    : QMainWindow(parent),
      doc_(std::move(document)),
      recovery_(std::move(recovery_file)),
      session_(std::make_unique<Session>(doc_)) {
  // Refit results reach the GUI thread through the event loop.
  session_->on_work = [this] {
    QMetaObject::invokeMethod(
        this, [this] { session_->pump(); }, Qt::QueuedConnection);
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
  if (smooth_cancel_) smooth_cancel_->cancel();
  smooth_.waitForFinished();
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
    status_->setText(
        q(fmt::format("{}{}: drag to correct{}", kSmplJointNames[static_cast<std::size_t>(joint)],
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
  fdock->setToolTip(
      "Every person of the loaded frames, worst MPERE first; MPERE against points per person");
  for (QTabBar* tabs : findChildren<QTabBar*>()) {  // the docks' tabs
    for (int t = 0; t < tabs->count(); ++t)
      tabs->setTabToolTip(t, tabs->tabText(t) == "Failures" ? fdock->toolTip() : dock->toolTip());
  }
  failure_timer_ = new QTimer(this);
  failure_timer_->setSingleShot(true);
  failure_timer_->setInterval(200);
  connect(failure_timer_, &QTimer::timeout, this, [this] {
    failures_->refresh();
    failures_->showPerson(frame_, person_);
    refreshTracks();
  });
  connect(failures_, &FailurePanel::personActivated, this, [this](std::size_t f, int person) {
    goToFrame(f);
    if (doc_->isLoaded(f)) selectPerson(person);
  });
  connect(failures_, &FailurePanel::loadAllRequested, this, &MainWindow::loadAllFrames);
  buildTrackUi();
  tabifyDockWidget(dock, findChild<QDockWidget*>("tracksDock"));
  dock->raise();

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
    level_label_->setText(
        q(l == 0 ? std::string("mesh level 0 (full)")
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

// ---- messages and the title ----

void MainWindow::showError(const QString& title, const QString& message) {
  last_error_ = message.toStdString();
  status_->setText(title + ": " + message);
  if (interactive_) QMessageBox::warning(this, title, message);
}

void MainWindow::updateTitle() {
  QString title = "HMR Studio";
  if (!doc_->input().empty()) title += " - " + q(doc_->input().filename().string());
  if (session_->modified()) title += " *";
  setWindowTitle(title);
}

// ---- long jobs ----

bool MainWindow::busy() const {
  return loading_ || smoothing_ || session_->refitsPending();
}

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

}  // namespace hmr::studio

// The studio window: its menus and actions, the recent files, drag and drop, About.
#include "main_window.h"
#include "main_window_parts.h"

namespace hmr::studio {

void MainWindow::buildMenus() {
  QMenu* file = menuBar()->addMenu("&File");
  addItem(file, "&Open scene...", QKeySequence::Open, this, [this] {
    const QString f =
        QFileDialog::getOpenFileName(this, "Open a frame (a sequence: any file in it)");
    if (f.isEmpty() || !confirmDiscard()) return;
    const QString results =
        QFileDialog::getExistingDirectory(this, "Results folder of hmr run (cancel: none)");
    openInput(p(f), p(results));
  });
  addItem(file, "Open &folder...", QKeySequence("Ctrl+Shift+O"), this, [this] {
    const QString d = QFileDialog::getExistingDirectory(this, "Open a sequence or dataset folder");
    if (d.isEmpty() || !confirmDiscard()) return;
    const QString results =
        QFileDialog::getExistingDirectory(this, "Results folder of hmr run (cancel: none)");
    openInput(p(d), p(results));
  });
  addItem(file, "Open &project...", QKeySequence("Ctrl+Alt+O"), this, [this] {
    const QString f =
        QFileDialog::getOpenFileName(this, "Open an annotation project", {}, "Projects (*.json)");
    if (!f.isEmpty() && confirmDiscard()) openProject(p(f));
  });
  recent_menu_ = file->addMenu("Open &recent");
  updateRecentMenu();
  file->addSeparator();
  addItem(file, "&Save project", QKeySequence::Save, this, [this] {
    std::filesystem::path path = doc_->projectPath();
    if (path.empty())
      path = p(QFileDialog::getSaveFileName(this, "Save project", "annotation.json",
                                            "Projects (*.json)"));
    if (!path.empty()) saveProject(path);
  });
  addItem(file, "Save project &as...", QKeySequence::SaveAs, this, [this] {
    const QString f =
        QFileDialog::getSaveFileName(this, "Save project", "annotation.json", "Projects (*.json)");
    if (!f.isEmpty()) saveProject(p(f));
  });
  file->addSeparator();
  addItem(file, "&Export selected person...", QKeySequence("Ctrl+E"), this,
          &MainWindow::exportSelected);
  addItem(file, "Export &all persons...", QKeySequence("Ctrl+Shift+E"), this,
          &MainWindow::exportAll);
  addItem(file, "Screens&hot...", QKeySequence("F12"), this, [this] {
    const QString f = QFileDialog::getSaveFileName(this, "Screenshot", "studio.png", "PNG (*.png)");
    if (!f.isEmpty()) saveScreenshot(p(f));
  });
  addItem(file, "Save scene &view image...", QKeySequence("Shift+F12"), this, [this] {
    const QString f =
        QFileDialog::getSaveFileName(this, "Scene view", "scene_view.png", "PNG (*.png)");
    if (!f.isEmpty()) saveScreenshot(p(f), scene_view_);
  });
  addItem(file, "Save &person views image...", QKeySequence("Ctrl+F12"), this, [this] {
    const QString f =
        QFileDialog::getSaveFileName(this, "Person views", "person_views.png", "PNG (*.png)");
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
  addItem(edit, "&Delete person (not a person)", QKeySequence::Delete, this,
          &MainWindow::deleteSelected);
  addItem(edit, "Reset all &joints", QKeySequence("Ctrl+Shift+J"), this,
          &MainWindow::resetAllJoints);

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
    person_layers_.mesh_opacity = person_layers_.mesh_opacity > 0.9   ? 0.3
                                  : person_layers_.mesh_opacity < 0.4 ? 0.55
                                                                      : 1.0;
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
    if (play_timer_->isActive())
      play_timer_->stop();
    else
      play_timer_->start();
  });

  buildTrackMenu();

  QMenu* help = menuBar()->addMenu("&Help");
  help->addAction("&About HMR Studio", this, &MainWindow::showAbout);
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
      if (path.extension() == ".json")
        openProject(path);
      else
        openInput(path, {});
    });
  }
}

void MainWindow::showAbout() {
  QMessageBox::about(
      this, "About HMR Studio",
      q(fmt::format(
          "HMR Studio {}\n\nHuman meshes from single-frame LiDAR (LiDAR-HMR).\nBody model: {} "
          "({} vertices)\nEngine: {} (frames without results, added persons); refits: "
          "smplify-cloud from the keypoints",
          HMR_VERSION, doc_->model().data().name, doc_->model().numVertices(),
          engineName(doc_->options().pipeline.engine))));
}

}  // namespace hmr::studio

// The studio window: opening inputs and projects, saving, autosave and recovery, screenshots,
// exports, leaving with unsaved work, going to a frame and loading every frame.
#include "main_window.h"
#include "main_window_parts.h"

namespace hmr::studio {

bool MainWindow::openInput(const std::filesystem::path& input,
                           const std::filesystem::path& results) {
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
  const QImage image = view == scene_view_    ? scene
                       : view == person_view_ ? person
                                              : grab().toImage();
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
      path = p(QFileDialog::getSaveFileName(this, "Save project", "annotation.json",
                                            "Projects (*.json)"));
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

void MainWindow::goToFrame(std::size_t index) {
  if (index >= doc_->frameCount()) return;
  frame_ = index;
  session_->setFrame(index);
  timeline_->blockSignals(true);
  timeline_->setValue(static_cast<int>(index));
  timeline_->blockSignals(false);
  frame_label_->setText(
      q(fmt::format("frame {} / {}  {}", index + 1, doc_->frameCount(), doc_->frameRef(index).id)));
  if (doc_->isLoaded(index)) {
    person_ = -1;
    rebuildScene();
    // The status bar describes the frame shown (not a refit or a person of the last one).
    status_->setText(q(fmt::format("frame {}: {} persons", doc_->frameRef(index).id,
                                   doc_->frame(index).persons.size())));
    followTrack();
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
      followTrack();
      emit frameReady(frame_);
    }
  });
  load_watcher_->setFuture(QtConcurrent::run([doc, index, token, bar]() -> StudioFrame {
    Control control(nullptr, token.get(), [bar](const Progress& pr) {
      QMetaObject::invokeMethod(
          bar,
          [bar, pr] {
            if (!bar) return;
            bar->setRange(0, static_cast<int>(pr.total));
            bar->setValue(static_cast<int>(pr.done));
          },
          Qt::QueuedConnection);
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

void MainWindow::scheduleFailureRefresh() {
  failure_timer_->start();
}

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
      QMetaObject::invokeMethod(
          this,
          [this, f, index, k] {
            if (!doc_->isLoaded(index)) doc_->install(index, std::move(*f));
            progress_->setValue(static_cast<int>(k + 1));
            scheduleFailureRefresh();
            if (index == frame_) goToFrame(frame_);
          },
          Qt::QueuedConnection);
    }
    QMetaObject::invokeMethod(
        this,
        [this, token] {
          if (!loading_) endJob();
          status_->setText(token->cancelled() ? "loading cancelled" : "every frame loaded");
          scheduleFailureRefresh();
          std::function<void()> action = std::move(after_load_all_);
          after_load_all_ = nullptr;
          if (action && !token->cancelled()) action();
        },
        Qt::QueuedConnection);
  });
}

}  // namespace hmr::studio

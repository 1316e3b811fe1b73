// The studio window: the persons of the frame (the scene, the person views, the table), the
// selection, and the edits it hands to the session (joints, refits, add, delete, undo).
#include "main_window.h"
#include "main_window_parts.h"

namespace hmr::studio {

StudioPerson* MainWindow::current() {
  return const_cast<StudioPerson*>(std::as_const(*this).current());
}

const StudioPerson* MainWindow::current() const {
  if (!doc_->isLoaded(frame_) || person_ < 0) return nullptr;
  const auto& persons = doc_->frame(frame_).persons;
  return static_cast<std::size_t>(person_) < persons.size()
             ? &persons[static_cast<std::size_t>(person_)]
             : nullptr;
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
    panel.caption = doc_->frameCount() ? fmt::format("{}: {} persons", doc_->frameRef(frame_).id,
                                                     scene_.persons.size())
                                       : "";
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
  widgets::PersonLayer layer =
      widgets::personLayer(sp.result, f.frame.persons, doc_->model(), level_);
  for (int j = 0; j < kNumJoints; ++j) {
    if (sp.user_set[static_cast<std::size_t>(j)])
      layer.markers.push_back(sp.keypoints.row(j).transpose());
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
  std::vector<widgets::Panel> panels =
      widgets::mperePanels(scene_, static_cast<std::size_t>(k), person_layers_);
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
      const widgets::PersonMetrics* m =
          k >= 0 ? &scene_.persons[static_cast<std::size_t>(k)].metrics : nullptr;
      const QString state = sp.deleted ? "deleted"
                            : sp.added ? (sp.edited ? "added, edited" : "added")
                                       : (sp.edited ? "edited" : "");
      const QString engine = q(r.engine.empty() ? "-" : r.engine);
      if (!filter.isEmpty() && !QString::number(r.id).contains(filter) &&
          !engine.contains(filter, Qt::CaseInsensitive) &&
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
      table_->setItem(row, kMpjpe,
                      m && m->has_truth ? numberItem(100 * m->mpjpe, 1) : textItem("-"));
      table_->setItem(row, kMpvpe,
                      m && m->has_truth ? numberItem(100 * m->mpvpe, 1) : textItem("-"));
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
  refreshTracks();
  if (const StudioPerson* sp = current()) {
    status_->setText(q(
        fmt::format("person {}{}: {} points, {:.1f} m{}", sp->result.id,
                    sp->result.track_id >= 0 ? fmt::format(" (track {})", sp->result.track_id) : "",
                    sp->result.num_points, sp->result.distance, sp->deleted ? " (deleted)" : "")));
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

std::optional<PersonKey> MainWindow::currentKey() const {
  const StudioPerson* sp = current();
  if (sp == nullptr) return std::nullopt;
  return PersonKey{frame_, sp->result.id};
}

void MainWindow::updateUndoActions() {
  if (undo_action_ == nullptr) return;
  undo_action_->setEnabled(session_->canUndo() || session_->dragging());
  redo_action_->setEnabled(session_->canRedo());
  undo_action_->setText(session_->canUndo() ? q("&Undo " + session_->undoText())
                                            : QString("&Undo"));
  redo_action_->setText(session_->canRedo() ? q("&Redo " + session_->redoText())
                                            : QString("&Redo"));
}

void MainWindow::onSessionChange(const SessionChange& c) {
  updateUndoActions();
  updateTitle();
  if (c.key.frame != frame_ || !doc_->isLoaded(frame_)) {  // shown when its frame is
    scheduleFailureRefresh();  // the panels (a track's strip) show other frames too
    return;
  }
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
      status_->setText(
          q(fmt::format("person {}: refit {:.0f} ms ({}{})", c.key.id, c.refit_seconds * 1000,
                        terminationName(sp->result.fit.termination),
                        m.starts_with(kHypothesisPrefix) ? "; " + m : std::string())));
    }
    emit refitDone();
  }
}

void MainWindow::undo() {
  const std::size_t at = session_->historyPosition();
  const std::optional<std::size_t> frame = session_->dragging() || at == 0
                                               ? std::nullopt
                                               : std::optional(session_->history()[at - 1].frame());
  if (frame && *frame != frame_) goToFrame(*frame);
  const std::string what = session_->canUndo() ? session_->undoText() : std::string();
  session_->undo();
  refreshTracks();
  if (!what.empty()) status_->setText(q("undone: " + what + " (Ctrl+Y redoes)"));
}

void MainWindow::redo() {
  const std::size_t at = session_->historyPosition();
  if (!session_->canRedo()) return;
  const std::size_t frame = session_->history()[at].frame();
  if (frame != frame_) goToFrame(frame);
  const std::string what = session_->redoText();
  session_->redo();
  refreshTracks();
  status_->setText(q("redone: " + what));
}

void MainWindow::deleteSelected() {
  if (const auto key = currentKey()) {
    session_->deletePerson(*key);
    status_->setText(q(fmt::format("person {} deleted (Ctrl+Z undoes)", key->id)));
  }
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
    QFuture<StudioPerson> future =
        QtConcurrent::run([doc, copy, seed] { return doc->addPersonAt(*copy, seed); });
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
  for (const StudioPerson& other : doc_->frame(frame).persons)
    added.result.id = std::max(added.result.id, other.result.id + 1);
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
    const Eigen::Vector3d at = sp->user_set[static_cast<std::size_t>(j)]
                                   ? sp->keypoints.row(j).transpose()
                                   : sp->result.joints.row(j).transpose();
    const auto px = r->toPixel(panel, at);
    if (!px) continue;
    const double d2 = (px->x() - pixel.x()) * (px->x() - pixel.x()) +
                      (px->y() - pixel.y()) * (px->y() - pixel.y());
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
  drag_reference_ = sp->user_set[static_cast<std::size_t>(joint)]
                        ? sp->keypoints.row(joint).transpose()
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

double MainWindow::dragRefitRate() const {
  return drag_rate_;
}

}  // namespace hmr::studio

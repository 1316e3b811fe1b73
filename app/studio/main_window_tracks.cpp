// The studio window: the track panel and the Track menu (propagate, keyframes, merge, split,
// delete, lock shape, export), following a track while playing.
#include <QInputDialog>
#include <algorithm>
#include <set>

#include "hmr/core/atomic_file.h"
#include "hmr/scene/track.h"
#include "main_window.h"
#include "main_window_parts.h"
#include "track_panel.h"

namespace hmr::studio {

void MainWindow::buildTrackUi() {
  auto* dock = new QDockWidget("Tracks", this);
  dock->setObjectName("tracksDock");
  dock->setToolTip(
      "The tracks of the sequence: select one to follow its person; edits that "
      "reach many frames");
  tracks_panel_ = new TrackPanel(*session_);
  dock->setWidget(tracks_panel_);
  addDockWidget(Qt::BottomDockWidgetArea, dock);
  connect(tracks_panel_, &TrackPanel::loadAllRequested, this, &MainWindow::loadAllFrames);
  connect(tracks_panel_, &TrackPanel::trackActivated, this, [this](std::size_t f, int id) {
    goToFrame(f);
    if (doc_->isLoaded(f)) selectPerson(session_->index({f, id}));
  });
  connect(tracks_panel_, &TrackPanel::frameActivated, this, [this](std::size_t f) {
    goToFrame(f);  // the track's person is selected there (once loaded: while following)
    followTrack(true);
  });
  connect(tracks_panel_, &TrackPanel::propagateRequested, this, &MainWindow::propagateSelected);
  connect(tracks_panel_, &TrackPanel::keyframeRequested, this, &MainWindow::toggleKeyframe);
  connect(tracks_panel_, &TrackPanel::interpolateRequested, this,
          &MainWindow::interpolateKeyframes);
  connect(tracks_panel_, &TrackPanel::splitRequested, this, &MainWindow::splitSelectedTrack);
  connect(tracks_panel_, &TrackPanel::deleteRequested, this, &MainWindow::deleteSelectedTrack);
  connect(tracks_panel_, &TrackPanel::lockShapeRequested, this, &MainWindow::lockSelectedShape);
  connect(tracks_panel_, &TrackPanel::smoothRequested, this, &MainWindow::smoothSelectedTrack);
  connect(tracks_panel_, &TrackPanel::mergeRequested, this, [this] {
    const std::optional<TrackInfo> t = tracks_panel_->selectedTrack();
    if (!t) return;
    // The tracks that could join: the sequence's others with no frame in common with this one.
    std::set<std::size_t> frames;
    for (const PersonKey& k : t->persons) frames.insert(k.frame);
    QStringList others;
    for (const TrackInfo& o : session_->tracks()) {
      const bool apart = std::none_of(o.persons.begin(), o.persons.end(),
                                      [&](const PersonKey& k) { return frames.count(k.frame); });
      if (o.sequence == t->sequence && o.id != t->id && apart)
        others << q(fmt::format("{} ({} frames)", o.id, o.persons.size()));
    }
    if (others.empty()) {
      showError("Merge tracks",
                q(fmt::format("every other track shares a frame with track {}", t->id)));
      return;
    }
    bool ok = false;
    const QString choice = QInputDialog::getItem(
        this, "Merge tracks", q(fmt::format("The track to join into track {}:", t->id)), others, 0,
        false, &ok);
    if (ok) mergeSelectedTrackWith(choice.section(' ', 0, 0).toInt());
  });
  connect(tracks_panel_, &TrackPanel::exportRequested, this, [this] {
    const QString dir = QFileDialog::getExistingDirectory(this, "Export the track into a folder");
    if (!dir.isEmpty()) exportSelectedTrackTo(p(dir));
  });
}

void MainWindow::buildTrackMenu() {
  QMenu* track = menuBar()->addMenu("&Track");
  addItem(track, "Propagate &forward", QKeySequence("Ctrl+]"), this,
          [this] { propagateSelected(tracks_panel_->propagateCount()); });
  addItem(track, "Propagate &backward", QKeySequence("Ctrl+["), this,
          [this] { propagateSelected(-tracks_panel_->propagateCount()); });
  addItem(track, "&Keyframe on / off", QKeySequence("K"), this, &MainWindow::toggleKeyframe);
  addItem(track, "&Interpolate between keyframes", QKeySequence("Ctrl+I"), this,
          &MainWindow::interpolateKeyframes);
  track->addSeparator();
  addItem(track, "&Merge with another track...", QKeySequence("Ctrl+M"), this,
          [this] { emit tracks_panel_->mergeRequested(); });
  addItem(track, "&Split the track here", QKeySequence("Ctrl+T"), this,
          &MainWindow::splitSelectedTrack);
  addItem(track, "&Delete the track", QKeySequence("Ctrl+Shift+Delete"), this,
          &MainWindow::deleteSelectedTrack);
  addItem(track, "&Lock the track's shape", QKeySequence("Ctrl+L"), this,
          &MainWindow::lockSelectedShape);
  addItem(track, "S&mooth the track over time", QKeySequence("Ctrl+Alt+M"), this,
          &MainWindow::smoothSelectedTrack);
  track->addSeparator();
  addItem(track, "&Export the track...", QKeySequence("Ctrl+Shift+T"), this,
          [this] { emit tracks_panel_->exportRequested(); });
}

void MainWindow::refreshTracks() {
  if (tracks_panel_ == nullptr) return;
  const StudioPerson* sp = current();
  tracks_panel_->refresh(frame_, sp != nullptr ? sp->result.id : -1,
                         tracks_panel_->following() ? followed_ : std::nullopt);
  if (const std::optional<TrackInfo> t = tracks_panel_->selectedTrack())
    followed_ = std::make_pair(t->sequence, t->id);
}

void MainWindow::followTrack(bool always) {
  if (!followed_ || !(always || tracks_panel_->following()) || !doc_->isLoaded(frame_)) return;
  if (sequenceOf(doc_->frameRef(frame_).id) != followed_->first) return;
  const auto& persons = doc_->frame(frame_).persons;
  for (std::size_t i = 0; i < persons.size(); ++i) {
    if (persons[i].result.track_id == followed_->second && !persons[i].deleted) {
      selectPerson(static_cast<int>(i));
      return;
    }
  }
}

void MainWindow::whenAllLoaded(const QString& what, std::function<void()> action) {
  bool all = true;
  for (std::size_t i = 0; i < doc_->frameCount(); ++i) all = all && doc_->isLoaded(i);
  if (all) {
    action();
    return;
  }
  after_load_all_ = std::move(action);
  loadAllFrames();
  status_->setText("loading every frame, then: " + what);
}

void MainWindow::propagateSelected(int count) {
  const std::optional<PersonKey> key = currentKey();
  if (!key || count == 0) return;
  const StudioPerson* sp = current();
  if (sp->result.track_id < 0 || sp->userSetCount() == 0) {
    showError("Propagate", sp->result.track_id < 0
                               ? "this person has no track (hmr run links the frames of a sequence)"
                               : "correct a joint of this person first: propagate carries the "
                                 "corrections to the other frames of its track");
    return;
  }
  whenAllLoaded("propagate", [this, key = *key, count] {
    const int n = session_->propagate(key, count);
    status_->setText(
        q(fmt::format("corrections of person {} propagated to {} {} frames; "
                      "refitting (Ctrl+Z undoes all of it)",
                      key.id, n, count > 0 ? "following" : "preceding")));
    refreshTracks();
  });
}

void MainWindow::toggleKeyframe() {
  const std::optional<PersonKey> key = currentKey();
  if (!key || current()->result.track_id < 0) return;
  const bool on = !current()->keyframe;
  session_->setKeyframe(*key, on);
  status_->setText(q(fmt::format("frame {} {} a keyframe of track {}", doc_->frameRef(frame_).id,
                                 on ? "is" : "is no longer", current()->result.track_id)));
  refreshTracks();
}

void MainWindow::editTrackWhenLoaded(const QString& title, const QString& refused,
                                     std::function<int(const PersonKey&)> edit,
                                     std::function<std::string(int)> done) {
  const std::optional<PersonKey> key = currentKey();
  if (!key) return;
  whenAllLoaded(title.toLower(), [this, key = *key, title, refused, edit, done] {
    const int n = edit(key);
    if (n == 0)
      showError(title, refused);
    else
      status_->setText(q(done(n)));
    refreshTracks();
  });
}

void MainWindow::interpolateKeyframes() {
  editTrackWhenLoaded(
      "Interpolate", "the track needs two keyframes with corrections and frames between them",
      [this](const PersonKey& k) { return session_->interpolateKeyframes(k); },
      [](int n) { return fmt::format("{} frames between keyframes interpolated; refitting", n); });
}

bool MainWindow::mergeSelectedTrackWith(int track_id) {
  const std::optional<PersonKey> key = currentKey();
  if (!key) return false;
  std::optional<PersonKey> other;
  const std::string sequence = sequenceOf(doc_->frameRef(frame_).id);
  for (const TrackInfo& t : session_->tracks())
    if (t.sequence == sequence && t.id == track_id) other = t.persons.front();
  std::string why = fmt::format("no track {} in the loaded frames", track_id);
  if (!other || !session_->mergeTracks(*key, *other, &why)) {
    showError("Merge tracks", q(why));
    return false;
  }
  status_->setText(q(fmt::format("track {} merged into track {} (Ctrl+Z undoes)", track_id,
                                 current()->result.track_id)));
  refreshTracks();
  return true;
}

void MainWindow::splitSelectedTrack() {
  const std::optional<PersonKey> key = currentKey();
  if (!key) return;
  const int id = session_->splitTrack(*key);
  if (id < 0) {
    showError("Split track", "select a person of a track after its first frame");
    return;
  }
  status_->setText(
      q(fmt::format("track split: frame {} on is track {}", doc_->frameRef(frame_).id, id)));
  refreshTracks();
}

void MainWindow::deleteSelectedTrack() {
  const std::optional<PersonKey> key = currentKey();
  if (!key) return;
  const int track = current()->result.track_id;
  const int n = session_->deleteTrack(*key);
  if (n > 0)
    status_->setText(q(fmt::format("track {} deleted in {} frames (Ctrl+Z undoes)", track, n)));
  refreshTracks();
}

void MainWindow::lockSelectedShape() {
  const std::optional<PersonKey> key = currentKey();
  if (!key) return;
  const int n = session_->lockShape(*key);
  if (n > 0)
    status_->setText(q(fmt::format(
        "the shape of person {} locked over {} frames of its track; refitting", key->id, n)));
  refreshTracks();
}

void MainWindow::smoothSelectedTrack() {
  const std::optional<PersonKey> key = currentKey();
  if (!key || smoothing_) return;
  whenAllLoaded("smooth track", [this, key = *key] {
    auto work = std::make_shared<std::optional<TrackSmoothing>>(session_->prepareSmoothing(key));
    if (!*work) {
      showError("Smooth track",
                "the track needs 3 or more bodies, and frames without corrections to change");
      return;
    }
    // The fits take a few seconds: on a worker, with progress and Cancel; applied here.
    smoothing_ = true;
    auto token = smooth_cancel_ = std::make_shared<CancelToken>();
    startJob(q(fmt::format("smoothing track {}", (*work)->track_id)));
    disconnect(cancel_, &QPushButton::clicked, this, nullptr);
    connect(cancel_, &QPushButton::clicked, this, [token] { token->cancel(); });
    std::shared_ptr<const Document> doc = doc_;
    smooth_ = QtConcurrent::run([this, doc, work, token] {
      const ProgressCallback report = [this](const Progress& p) {
        QMetaObject::invokeMethod(
            this,
            [this, p] {
              progress_->setRange(0, static_cast<int>(p.total));
              progress_->setValue(static_cast<int>(p.done));
            },
            Qt::QueuedConnection);
        return true;
      };
      refineSmoothing(**work, doc->model(), Control(nullptr, token.get(), report));
      QMetaObject::invokeMethod(
          this,
          [this, work] {
            smoothing_ = false;
            endJob();
            const int n = session_->applySmoothing(**work);
            status_->setText(
                (*work)->cancelled
                    ? QString("smoothing cancelled")
                    : q(fmt::format("{} frames of track {} smoothed and fitted to their points", n,
                                    (*work)->track_id)));
            refreshTracks();
          },
          Qt::QueuedConnection);
    });
  });
}

bool MainWindow::exportSelectedTrackTo(const std::filesystem::path& dir) {
  const std::optional<PersonKey> key = currentKey();
  const std::optional<TrackInfo> t = key ? session_->track(*key) : std::nullopt;
  if (!t) {
    showError("Export track", "select a person with a track");
    return false;
  }
  try {
    createDirectories(dir);
    const TrackMotion m = session_->trackMotion(*t);
    if (m.bodies.empty()) throw InputError("the track has no body left (every frame deleted)");
    const std::filesystem::path stem = writeTrackMotionFiles(dir, m, doc_->model());
    status_->setText(q(
        fmt::format("track {}: {} frames -> {}.npz, .bvh", t->id, m.bodies.size(), stem.string())));
    return true;
  } catch (const std::exception& e) {
    showError("Export track", q(e.what()));
    return false;
  }
}

}  // namespace hmr::studio

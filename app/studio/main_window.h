#pragma once
// HMR Studio's main window: the scene view, the linked front and side views of the selected
// person, the person table, the timeline. Edits, their undo history and the refits live in the
// Qt-free Session (session.h), which the window observes; long work (frame loading, the engine,
// refits) runs on worker threads with progress and cancel in the status bar.
#include <QFutureWatcher>
#include <QMainWindow>
#include <chrono>
#include <functional>
#include <memory>
#include <optional>

#include "document.h"
#include "hmr/widgets/renderer.h"
#include "hmr/widgets/scene.h"
#include "session.h"

class QLabel;
class QLineEdit;
class QProgressBar;
class QPushButton;
class QSlider;
class QTableWidget;
class QTimer;
class QMenu;
class QAction;

namespace hmr::studio {

class RenderView;
class FailurePanel;
class TrackPanel;

class MainWindow : public QMainWindow {
  Q_OBJECT

 public:
  MainWindow(std::shared_ptr<Document> document, std::filesystem::path recovery_file,
             QWidget* parent = nullptr);
  ~MainWindow() override;

  // Opening (errors are shown in a message box and returned as false; nothing changes then).
  bool openInput(const std::filesystem::path& input, const std::filesystem::path& results);
  bool openProject(const std::filesystem::path& path);
  // A recovery file: opened as a project whose corrections are unsaved (title *, Quit asks);
  // saving asks for a project path (the recovery file is not the project).
  bool openRecovery(const std::filesystem::path& path);
  bool saveProject(const std::filesystem::path& path);
  // The window (view == nullptr) or one view's rendered image, as PNG (written atomically).
  bool saveScreenshot(const std::filesystem::path& path, RenderView* view = nullptr);
  // Per person: smplx-style parameters (.npz, .json), mesh (.obj), keypoints (.json); all
  // persons of the loaded frames (.npz, .ply, keypoints) and metrics.csv.
  bool exportSelectedTo(const std::filesystem::path& dir);
  bool exportAllTo(const std::filesystem::path& dir);
  void autosave();  // writes the recovery file when there are unsaved changes

  // The current frame and person (index into the frame's persons; -1 none).
  std::size_t currentFrame() const { return frame_; }
  int selectedPerson() const { return person_; }
  void goToFrame(std::size_t index);
  void selectPerson(int index);
  bool busy() const;  // a load, refit or smoothing is running (or its result waits)

  // Edits, each one undoable (also reachable through menus and the mouse).
  void moveJoint(int joint, const Eigen::Vector3d& position);  // sets the keypoint and refits
  void undo();
  void redo();
  void refitSelected();
  void deleteSelected();
  void addPersonAt(const Eigen::Vector3d& seed);
  void resetJoint(int joint);
  void resetAllJoints();

  // Tracks (the track panel's buttons and the Track menu; session.h): the selected person's
  // track. Edits that reach other frames load every frame first (on a worker, with progress)
  // and run when that is done; each is one undo step.
  void propagateSelected(int count);  // > 0: the following frames, < 0: the preceding ones
  void toggleKeyframe();
  void interpolateKeyframes();
  bool mergeSelectedTrackWith(int track_id);  // that track joins the selected one
  void splitSelectedTrack();
  void deleteSelectedTrack();
  void lockSelectedShape();
  void smoothSelectedTrack();
  bool exportSelectedTrackTo(const std::filesystem::path& dir);  // .npz (AMASS) and .bvh
  TrackPanel* trackPanel() { return tracks_panel_; }

  // Drag simulation for tests and the mouse: a drag of `joint` of the selected person.
  void beginJointDrag(int joint);
  void dragJointTo(const Eigen::Vector3d& position);
  void endJointDrag();
  double dragRefitRate() const;  // refits finished per second during the last drag

  // Tests: no modal dialogs (errors go to the status bar and lastError()).
  void setInteractive(bool on) { interactive_ = on; }
  bool interactive() const { return interactive_; }
  const std::string& lastError() const { return last_error_; }

  Session& session() { return *session_; }
  Document& document() { return *doc_; }
  RenderView* sceneView() { return scene_view_; }
  RenderView* personView() { return person_view_; }
  QTableWidget* personTable() { return table_; }
  FailurePanel* failurePanel() { return failures_; }
  bool loadingAll() const { return load_all_.isRunning(); }
  void startLoadAll() { loadAllFrames(); }
  const widgets::SceneData& scene() const { return scene_; }
  // The scene index of a document person (-1 when deleted / not shown).
  int sceneIndex(int person) const;

 signals:
  void frameReady(std::size_t index);  // a frame was loaded and shown
  void refitDone();                    // a refit finished and was applied

 protected:
  void closeEvent(QCloseEvent*) override;
  void dragEnterEvent(QDragEnterEvent*) override;
  void dropEvent(QDropEvent*) override;

 private:
  void buildUi();
  void buildMenus();
  void showOpened(const std::filesystem::path& recent);
  void rebuildScene();
  void updateSceneLayer(int person, bool reassign = true);
  void refreshTable();
  void refreshPersonView();
  void updateTitle();
  void startJob(const QString& what);
  void endJob();
  void onSceneClicked(int panel, QPointF pixel, Qt::KeyboardModifiers modifiers);
  bool grabJoint(int panel, QPointF pixel);
  int jointAt(int panel, QPointF pixel) const;  // the joint drawn within 10 pixels (-1: none)
  void onSessionChange(const SessionChange& change);
  void updateUndoActions();
  std::optional<PersonKey> currentKey() const;
  void addRecent(const QString& path);
  void updateRecentMenu();
  bool confirmDiscard();  // unsaved corrections: Save / Discard / Cancel (false: cancel)
  void exportSelected();
  void exportAll();
  void showAbout();
  void loadAllFrames();  // every frame not loaded yet, on a worker (the failure panel)
  // Runs `action` now when every frame is loaded, else after loadAllFrames() finishes (not
  // when it is cancelled); a newer action replaces a waiting one.
  void whenAllLoaded(const QString& what, std::function<void()> action);
  // A track edit of the selected person that reaches every frame: run once all are loaded;
  // its count goes to the status line (`done`), or `refused` to an error titled `title` when
  // it changed nothing.
  void editTrackWhenLoaded(const QString& title, const QString& refused,
                           std::function<int(const PersonKey&)> edit,
                           std::function<std::string(int)> done);
  void buildTrackUi();
  void buildTrackMenu();
  void refreshTracks();
  // The followed track's person selected in the frame shown (while following, or `always`).
  void followTrack(bool always = false);
  void scheduleFailureRefresh();
  void showError(const QString& title, const QString& message);
  StudioPerson* current();
  const StudioPerson* current() const;

  std::shared_ptr<Document> doc_;
  std::filesystem::path recovery_;
  bool interactive_ = true;
  std::string last_error_;
  std::size_t frame_ = 0;
  int person_ = -1;
  widgets::SceneData scene_;
  std::vector<int> scene_to_doc_;  // scene person index -> document person index
  std::unique_ptr<Session> session_;
  QAction* undo_action_ = nullptr;
  QAction* redo_action_ = nullptr;

  RenderView* scene_view_ = nullptr;
  RenderView* person_view_ = nullptr;
  QTableWidget* table_ = nullptr;
  QLineEdit* filter_ = nullptr;
  QSlider* timeline_ = nullptr;
  QLabel* frame_label_ = nullptr;
  QProgressBar* progress_ = nullptr;
  QPushButton* cancel_ = nullptr;
  QLabel* status_ = nullptr;
  QTimer* autosave_timer_ = nullptr;
  QTimer* play_timer_ = nullptr;
  QMenu* recent_menu_ = nullptr;
  QAction* mpere_action_ = nullptr;
  QAction* names_action_ = nullptr;
  QAction* ground_action_ = nullptr;
  QAction* wire_action_ = nullptr;
  FailurePanel* failures_ = nullptr;
  TrackPanel* tracks_panel_ = nullptr;
  std::function<void()> after_load_all_;
  std::optional<std::pair<std::string, int>> followed_;  // (sequence, track id)
  QSlider* level_slider_ = nullptr;
  QLabel* level_label_ = nullptr;
  int level_ = 0;  // the mesh hierarchy level drawn (0: full mesh)
  QTimer* failure_timer_ = nullptr;
  QFuture<void> load_all_;
  QFuture<void> smooth_;  // Track > Smooth's fits
  std::shared_ptr<CancelToken> smooth_cancel_;
  bool smoothing_ = false;  // until its result is applied
  std::shared_ptr<CancelToken> load_all_cancel_;
  widgets::LayerOptions scene_layers_, person_layers_;

  // Frame loading.
  std::unique_ptr<QFutureWatcher<StudioFrame>> load_watcher_;
  std::shared_ptr<CancelToken> load_cancel_;
  std::size_t loading_frame_ = 0;
  bool loading_ = false;

  int drag_joint_ = -1;
  int hover_joint_ = -1;  // the joint under the cursor in the person views
  Eigen::Vector3d drag_reference_ = Eigen::Vector3d::Zero();
  int drag_refits_ = 0;
  std::chrono::steady_clock::time_point drag_start_, drag_last_refit_;
  double drag_rate_ = 0;
};

}  // namespace hmr::studio

// GUI tests of hmr-studio (label gui): the real window under Xvfb, driven by mouse and key
// events: open a generated scene, select a person by clicking it, drag a joint (continuous
// refits), undo, redo, delete a false person, add one by shift-clicking a cluster, save, reload
// and compare; autosave and restore; a corrupt project changes nothing; a frame without cached
// results is reconstructed on a worker thread while the window keeps running.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <QApplication>
#include <QElapsedTimer>
#include <QMouseEvent>
#include <QPushButton>
#include <QSlider>
#include <QSpinBox>
#include <QTableWidget>
#include <QTest>
#include <QTimer>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>

#include "document.h"
#include "failure_panel.h"
#include "hmr/body/body_params.h"
#include "hmr/body/model_npz.h"
#include "hmr/io/json_file.h"
#include "hmr/io/mesh_io.h"
#include "hmr/io/npy.h"
#include "hmr/plugins/builtin_readers.h"
#include "hmr/scene/frame_source.h"
#include "hmr/scene/pipeline.h"
#include "hmr/sim/sensor.h"
#include "hmr/sim/synth.h"
#include "hmr/solve/refit.h"
#include "main_window.h"
#include "render_view.h"
#include "track_panel.h"

#ifdef HMR_HAVE_NET
#include "network_body.h"
#endif

namespace fs = std::filesystem;
using hmr::studio::Document;
using hmr::studio::MainWindow;
using hmr::studio::StudioPerson;

namespace {

const fs::path kData = HMR_GUI_DATA;  // the render fixture: scene/ (1 frame, 8 persons), results/

std::shared_ptr<Document> makeDocument(hmr::BodyNetwork network = {}) {
  hmr::builtinReaders();
  static auto model = std::make_shared<const hmr::BodyModel>(hmr::loadBodyModel(HMR_TEST_MODEL));
  static auto prior = std::make_shared<const hmr::PosePrior>(hmr::PosePrior::load(HMR_TEST_PRIOR));
  hmr::studio::DocumentOptions o;
  if (network) {
    o.pipeline.engine = hmr::PersonEngine::kLidarHmr;
    o.network = std::move(network);
  }
  o.user = "gui-test";
  return std::make_shared<Document>(model, prior, o);
}

fs::path tempDir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("hmr_studio_gui_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// Runs the event loop until `done` or the timeout (seconds).
bool waitFor(const std::function<bool()>& done, double seconds = 120) {
  QElapsedTimer t;
  t.start();
  while (!done()) {
    if (t.elapsed() > seconds * 1000) return false;
    QApplication::processEvents(QEventLoop::AllEvents, 20);
    QTest::qWait(5);
  }
  return true;
}

void sendMouse(QWidget* w, QEvent::Type type, QPointF at,
               Qt::KeyboardModifiers mods = Qt::NoModifier) {
  const Qt::MouseButton button = type == QEvent::MouseMove ? Qt::NoButton : Qt::LeftButton;
  const Qt::MouseButtons buttons =
      type == QEvent::MouseButtonRelease ? Qt::NoButton : Qt::LeftButton;
  QMouseEvent e(type, at, w->mapToGlobal(at.toPoint()), button, buttons, mods);
  QApplication::sendEvent(w, &e);
}

void click(QWidget* w, QPointF at, Qt::KeyboardModifiers mods = Qt::NoModifier) {
  sendMouse(w, QEvent::MouseButtonPress, at, mods);
  sendMouse(w, QEvent::MouseButtonRelease, at, mods);
}

struct Window {
  std::shared_ptr<Document> doc;
  fs::path recovery;
  std::unique_ptr<MainWindow> w;
  explicit Window(const fs::path& dir, hmr::BodyNetwork network = {})
      : doc(makeDocument(std::move(network))), recovery(dir / "recovery.json") {
    w = std::make_unique<MainWindow>(doc, recovery);
    w->setInteractive(false);
    w->resize(1280, 800);
    w->show();
    // Menu shortcuts need the active window (Xvfb has no window manager to give it).
    QApplication::setActiveWindow(w.get());
    (void)QTest::qWaitForWindowExposed(w.get());
    QApplication::processEvents();
  }
  bool open(const fs::path& input, const fs::path& results) {
    if (!w->openInput(input, results)) return false;
    return waitFor([&] { return doc->isLoaded(w->currentFrame()) && !w->busy(); });
  }
  bool settle() {
    return waitFor([&] { return !w->busy(); });
  }
  StudioPerson& person(int i) {
    return doc->frame(w->currentFrame()).persons.at(static_cast<std::size_t>(i));
  }
};

double distance(const hmr::JointPositions& a, int j, const Eigen::Vector3d& to) {
  return (a.row(j).transpose() - to).norm();
}

}  // namespace

TEST(StudioGui, OpenSelectDragRefitUndoRedoDeleteAddSaveReload) {
  const fs::path dir = tempDir("loop");
  Window win(dir);
  ASSERT_TRUE(win.open(kData / "scene", kData / "results")) << win.w->lastError();
  MainWindow& w = *win.w;
  const auto& persons = win.doc->frame(0).persons;
  ASSERT_GE(persons.size(), 4U);

  // Select a person by clicking one of its points in the scene view.
  hmr::studio::RenderView* scene = w.sceneView();
  scene->image();  // rendered: the picking transforms exist
  const int target = 2;
  const int k = w.sceneIndex(target);
  ASSERT_GE(k, 0);
  const auto& pts = w.scene().persons[static_cast<std::size_t>(k)].points;
  ASSERT_FALSE(pts.empty());
  std::optional<Eigen::Vector2d> px;
  for (int i : pts) {  // a point of this person that no other person's point covers
    px = scene->renderer()->toPixel(
        0, w.scene().cloud.points[static_cast<std::size_t>(i)].cast<double>());
    if (px) break;
  }
  ASSERT_TRUE(px.has_value());
  click(scene, {px->x(), px->y()});
  EXPECT_EQ(w.selectedPerson(), target);
  const auto rows = w.personTable()->selectionModel()->selectedRows();
  ASSERT_EQ(rows.size(), 1);
  EXPECT_EQ(w.personTable()->item(rows.front().row(), 0)->data(Qt::UserRole).toInt(), target);

  // Drag the left wrist in the front view: continuous refits follow, one undo step at the end.
  hmr::studio::RenderView* view = w.personView();
  view->image();
  const StudioPerson before = win.person(target);
  const int wrist = *hmr::smplJointIndex("left_wrist");
  const Eigen::Vector3d start = before.result.joints.row(wrist).transpose();
  const auto at = view->renderer()->toPixel(0, start);
  ASSERT_TRUE(at.has_value());
  sendMouse(view, QEvent::MouseButtonPress, {at->x(), at->y()});
  for (int step = 1; step <= 30; ++step) {
    sendMouse(view, QEvent::MouseMove, {at->x() + step, at->y() - step});
    QTest::qWait(20);
    QApplication::processEvents();
  }
  sendMouse(view, QEvent::MouseButtonRelease, {at->x() + 30, at->y() - 30});
  ASSERT_TRUE(win.settle());
  const StudioPerson& moved = win.person(target);
  ASSERT_TRUE(moved.user_set[static_cast<std::size_t>(wrist)]);
  const Eigen::Vector3d goal = moved.keypoints.row(wrist).transpose();
  EXPECT_GT((goal - start).norm(), 0.05) << "the drag moved the keypoint";
  EXPECT_LT(distance(moved.result.joints, wrist, goal), distance(before.result.joints, wrist, goal))
      << "the refit moved the body's wrist towards the dragged keypoint";
  EXPECT_TRUE(moved.edited);
  EXPECT_EQ(moved.changed_by, "gui-test");
  // The whole body, not only the wrist: the joints off the wrist's chain stay where the engine
  // put them, and the joints the user did not touch are no further from the truth.
  std::array<bool, hmr::kNumJoints> corrected{};
  corrected[static_cast<std::size_t>(wrist)] = true;
  const hmr::CorrectionReach reach =
      hmr::correctionReach(corrected, win.doc->options().refit.chain_depth);
  double off_chain = 0;
  int n_off = 0;
  for (int j = 0; j < hmr::kNumJoints; ++j) {
    if (reach.moves[static_cast<std::size_t>(j)] || reach.follows[static_cast<std::size_t>(j)])
      continue;
    off_chain += distance(moved.result.joints, j, before.result.joints.row(j).transpose());
    ++n_off;
  }
  EXPECT_LT(off_chain / n_off, 0.02) << "mean movement of the joints off the wrist's chain";
  for (const hmr::PersonAnnotation& t : win.doc->frame(0).frame.persons) {
    if (t.id != before.result.annotation_id || !t.params) continue;
    const hmr::JointPositions truth = win.doc->model().forward(*t.params).joints;
    double e_before = 0, e_after = 0;
    for (const int j : hmr::kEvalJoints) {
      if (j == wrist) continue;
      e_before += distance(before.result.joints, j, truth.row(j).transpose()) / 14;
      e_after += distance(moved.result.joints, j, truth.row(j).transpose()) / 14;
    }
    std::printf("MPJPE of the untouched joints: %.2f -> %.2f cm\n", 100 * e_before, 100 * e_after);
    EXPECT_LE(e_after, e_before + 0.01) << "the untouched joints did not get worse";
  }
  EXPECT_EQ(w.session().history().size(), 1U);
  std::printf("refits during the drag: %.1f per second\n", w.dragRefitRate());
  EXPECT_GT(w.dragRefitRate(), 0);

  // Undo and redo (Ctrl+Z, Ctrl+Shift+Z).
  const hmr::BodyParams refitted = moved.result.params;
  QTest::keyClick(&w, Qt::Key_Z, Qt::ControlModifier);
  EXPECT_FALSE(win.person(target).user_set[static_cast<std::size_t>(wrist)]);
  EXPECT_TRUE(win.person(target).result.params.pose.isApprox(before.result.params.pose));
  QTest::keyClick(&w, Qt::Key_Z, Qt::ControlModifier | Qt::ShiftModifier);
  EXPECT_TRUE(win.person(target).user_set[static_cast<std::size_t>(wrist)]);
  EXPECT_TRUE(win.person(target).result.params.pose.isApprox(refitted.pose));

  // Delete a false person (Delete key), undoably.
  w.selectPerson(0);
  const int deleted_id = win.person(0).result.id;
  QTest::keyClick(&w, Qt::Key_Delete);
  EXPECT_TRUE(win.person(0).deleted);
  EXPECT_EQ(w.sceneIndex(0), -1) << "a deleted person leaves the views";
  EXPECT_EQ(w.session().history().size(), 2U);

  // Add a person by shift-clicking a point of the deleted person's cluster.
  scene->image();
  const auto& cloud = w.scene().cloud;
  std::optional<Eigen::Vector2d> add_px;
  const hmr::Box3 box = win.person(0).result.box;
  for (std::size_t i = 0; i < cloud.size() && !add_px; ++i) {
    if (!w.scene().is_ground.empty() && w.scene().is_ground[i]) continue;
    if (!box.contains(cloud.points[i].cast<double>(), 0)) continue;
    add_px = scene->renderer()->toPixel(0, cloud.points[i].cast<double>());
  }
  ASSERT_TRUE(add_px.has_value());
  const std::size_t count = win.doc->frame(0).persons.size();
  click(scene, {add_px->x(), add_px->y()}, Qt::ShiftModifier);
  ASSERT_TRUE(waitFor([&] { return win.doc->frame(0).persons.size() == count + 1; }, 60))
      << w.lastError();
  const StudioPerson added = win.doc->frame(0).persons.back();
  EXPECT_TRUE(added.added);
  EXPECT_TRUE(added.result.reconstructed);
  EXPECT_GT(added.result.num_points, 10);
  EXPECT_EQ(w.session().history().size(), 3U);

  // Save, reload in a fresh document, compare.
  const fs::path project = dir / "annotation.json";
  ASSERT_TRUE(w.saveProject(project)) << w.lastError();
  EXPECT_FALSE(w.session().modified());
  const nlohmann::json saved = hmr::readJsonFile(project);
  EXPECT_EQ(saved.at("format"), "hmr-studio-project");
  EXPECT_EQ(saved.at("version"), hmr::studio::kProjectVersion);
  auto doc2 = makeDocument();
  doc2->loadProject(project);
  ASSERT_EQ(doc2->frameCount(), 1U);
  doc2->install(0, doc2->loadFrame(0));
  const auto& reloaded = doc2->frame(0).persons;
  ASSERT_EQ(reloaded.size(), count + 1);
  EXPECT_TRUE(reloaded[0].deleted);
  EXPECT_EQ(reloaded[0].result.id, deleted_id);
  EXPECT_TRUE(reloaded[static_cast<std::size_t>(target)].user_set[static_cast<std::size_t>(wrist)]);
  EXPECT_TRUE(reloaded[static_cast<std::size_t>(target)].keypoints.row(wrist).isApprox(
      win.person(target).keypoints.row(wrist), 1e-9));
  EXPECT_TRUE(
      reloaded[static_cast<std::size_t>(target)].result.params.pose.isApprox(refitted.pose, 1e-9));
  EXPECT_TRUE(reloaded.back().added);
  EXPECT_TRUE(reloaded.back().result.params.betas.isApprox(added.result.params.betas, 1e-9));
  EXPECT_TRUE(reloaded.back().result.vertices.isApprox(added.result.vertices, 1e-9));
}

// Two persons edited in quick succession (the second before the first refit is back): two undo
// steps, undone one at a time (Ctrl+Z), redone with Ctrl+Y; a plain click beside every person
// selects nothing and adds nobody.
TEST(StudioGui, QuickEditsOnTwoPersonsUndoOneAtATime) {
  const fs::path dir = tempDir("two");
  Window win(dir);
  ASSERT_TRUE(win.open(kData / "scene", kData / "results"));
  MainWindow& w = *win.w;
  const int knee = *hmr::smplJointIndex("left_knee"), wrist = *hmr::smplJointIndex("right_wrist");
  w.selectPerson(1);
  const StudioPerson a0 = win.person(1);
  w.moveJoint(knee, a0.result.joints.row(knee).transpose() + Eigen::Vector3d(0.1, 0, 0.05));
  w.selectPerson(2);
  const StudioPerson b0 = win.person(2);
  w.moveJoint(wrist, b0.result.joints.row(wrist).transpose() + Eigen::Vector3d(0, 0.1, 0.1));
  EXPECT_EQ(w.session().history().size(), 2U);
  ASSERT_TRUE(win.settle());
  const StudioPerson a1 = win.person(1);
  EXPECT_FALSE(a1.refit_pending);
  EXPECT_FALSE(win.person(2).refit_pending);
  QTest::keyClick(&w, Qt::Key_Z, Qt::ControlModifier);
  EXPECT_FALSE(win.person(2).user_set[static_cast<std::size_t>(wrist)]);
  EXPECT_EQ(win.person(2).result.params.pose, b0.result.params.pose);
  EXPECT_TRUE(win.person(1).user_set[static_cast<std::size_t>(knee)]) << "the first edit stays";
  QTest::keyClick(&w, Qt::Key_Z, Qt::ControlModifier);
  EXPECT_FALSE(win.person(1).user_set[static_cast<std::size_t>(knee)]);
  EXPECT_EQ(win.person(1).result.params.pose, a0.result.params.pose);
  QTest::keyClick(&w, Qt::Key_Y, Qt::ControlModifier);
  EXPECT_TRUE(win.person(1).user_set[static_cast<std::size_t>(knee)]);
  EXPECT_EQ(win.person(1).result.params.pose, a1.result.params.pose)
      << "redo brings the refitted body";
  EXPECT_TRUE(w.windowTitle().endsWith("*"));

  hmr::studio::RenderView* scene = w.sceneView();
  scene->image();
  std::optional<Eigen::Vector2d> px;
  for (std::size_t i = 0; i < w.scene().cloud.size() && !px; ++i) {
    if (w.scene().point_owner[i] >= 0) continue;
    px = scene->renderer()->toPixel(0, w.scene().cloud.points[i].cast<double>());
  }
  ASSERT_TRUE(px.has_value());
  const std::size_t count = win.doc->frame(0).persons.size();
  click(scene, {px->x(), px->y()});
  QApplication::processEvents();
  EXPECT_EQ(win.doc->frame(0).persons.size(), count) << "a plain click never adds a person";
}

TEST(StudioGui, AutosaveWritesARecoveryFileThatRestores) {
  const fs::path dir = tempDir("autosave");
  {
    Window win(dir);
    ASSERT_TRUE(win.open(kData / "scene", kData / "results"));
    win.w->autosave();
    EXPECT_FALSE(fs::exists(win.recovery)) << "nothing to recover before an edit";
    win.w->selectPerson(1);
    QTest::keyClick(win.w.get(), Qt::Key_Delete);
    win.w->autosave();
    ASSERT_TRUE(fs::exists(win.recovery));
    // The window is dropped without saving (a crash, as far as the project is concerned).
  }
  Window again(dir);
  ASSERT_TRUE(again.w->openRecovery(again.recovery)) << again.w->lastError();
  ASSERT_TRUE(waitFor([&] { return again.doc->isLoaded(0) && !again.w->busy(); }));
  EXPECT_TRUE(again.doc->frame(0).persons.at(1).deleted);
  EXPECT_FALSE(again.doc->frame(0).persons.at(0).deleted);
  // Restored corrections are unsaved: the title says so, and closing keeps the recovery file
  // (no one to ask in this test, so nothing is discarded).
  EXPECT_TRUE(again.w->session().modified());
  EXPECT_TRUE(again.w->windowTitle().endsWith("*"));
  EXPECT_TRUE(again.doc->projectPath().empty()) << "Save asks for a project, not the recovery file";
  again.w->close();
  EXPECT_TRUE(fs::exists(again.recovery)) << "quitting did not delete the restored corrections";
}

TEST(StudioGui, CorruptProjectGivesAClearMessageAndChangesNothing) {
  const fs::path dir = tempDir("corrupt");
  Window win(dir);
  ASSERT_TRUE(win.open(kData / "scene", kData / "results"));
  win.w->selectPerson(0);
  QTest::keyClick(win.w.get(), Qt::Key_Delete);
  const std::size_t persons = win.doc->frame(0).persons.size();
  const auto write = [&](const std::string& name, const std::string& text) {
    std::ofstream(dir / name) << text;
    return dir / name;
  };
  const std::string scene = (kData / "scene").string();
  struct Case {
    std::string file, text, message;
  };
  const std::vector<Case> cases = {
      {"torn.json", R"({"format": "hmr-studio-project", "version": 1, "fra)", "torn.json"},
      {"other.json", R"({"frames": []})", "not an HMR Studio project"},
      {"v3.json", R"({"format": "hmr-studio-project", "version": 3, "input": "x", "frames": []})",
       "project version 3"},
      {"source.json",
       R"({"format": "hmr-studio-project", "version": 1, "input": ")" + scene +
           R"(", "frames": [{"id": "frame_000000", "persons": [{"id": 1, "source": "robot",)"
           R"( "deleted": false, "edited": false, "box": {"center": [0,0,0],)"
           R"( "size": [1,1,1], "yaw": 0}, "keypoints": {}}]}]})",
       "frames[0]: persons[0]: key 'source' must be \"engine\" or \"user\""},
      {"joint.json",
       R"({"format": "hmr-studio-project", "version": 1, "input": ")" + scene +
           R"(", "frames": [{"id": "frame_000000", "persons": [{"id": 1, "source": "engine",)"
           R"( "deleted": false, "edited": false, "box": {"center": [0,0,0],)"
           R"( "size": [1,1,1], "yaw": 0}, "keypoints": {"left_tail": [0,0,0]}}]}]})",
       "unknown joint 'left_tail'"},
      {"noinput.json",
       R"({"format": "hmr-studio-project", "version": 1, "input": "no/such/dir", "frames": []})",
       "does not exist"},
  };
  for (const Case& c : cases) {
    const fs::path f = write(c.file, c.text);
    EXPECT_FALSE(win.w->openProject(f)) << c.file;
    EXPECT_NE(win.w->lastError().find(c.message), std::string::npos)
        << c.file << ": " << win.w->lastError();
    EXPECT_NE(win.w->lastError().find(c.file), std::string::npos)
        << "names the file: " << win.w->lastError();
    // Nothing changed: the same input, the edit still there, still undoable.
    ASSERT_TRUE(win.doc->isLoaded(0));
    EXPECT_EQ(win.doc->frame(0).persons.size(), persons);
    EXPECT_TRUE(win.doc->frame(0).persons[0].deleted);
    EXPECT_EQ(win.w->session().history().size(), 1U);
  }
}

TEST(StudioGui, FrameWithoutResultsIsReconstructedOnAWorkerWhileTheWindowRuns) {
  const fs::path dir = tempDir("engine");
  Window win(dir);
  int ticks = 0;
  QTimer timer;
  QObject::connect(&timer, &QTimer::timeout, [&] { ++ticks; });
  timer.start(50);
  ASSERT_TRUE(win.w->openInput(kData / "scene" / "frame_000000.pcd", {}));
  EXPECT_TRUE(win.w->busy()) << "the engine runs after openInput returns";
  ASSERT_TRUE(waitFor([&] { return win.doc->isLoaded(0) && !win.w->busy(); }, 300));
  EXPECT_GE(ticks, 3) << "the event loop ran during the reconstruction";
  EXPECT_GE(win.doc->frame(0).persons.size(), 3U);
  for (const StudioPerson& p : win.doc->frame(0).persons)
    EXPECT_EQ(p.result.engine, "smplify-cloud");
}

#ifdef HMR_HAVE_NET
// With the shipped weights the studio reconstructs with the learned engine (hmr-studio's
// default when they are found), and an added person gets it too.
TEST(StudioGui, TheLearnedEngineReconstructsAFrameWithoutResults) {
  const fs::path dir = tempDir("net");
  auto model = std::make_shared<const hmr::BodyModel>(hmr::loadBodyModel(HMR_TEST_MODEL));
  hmr::LidarHmrNet::setThreads(1);
  Window win(dir,
             hmr::app::bodyNetwork(std::make_shared<const hmr::LidarHmrNet>(
                 hmr::LidarHmrNet::load(fs::path(HMR_TEST_RESOURCES) / "lidar_hmr.pt", model))));
  ASSERT_TRUE(win.open(kData / "scene" / "frame_000000.pcd", {}));
  const auto& persons = win.doc->frame(0).persons;
  ASSERT_GE(persons.size(), 3U);
  for (const StudioPerson& p : persons) {
    EXPECT_EQ(p.result.engine, "lidar-hmr");
    EXPECT_EQ(p.result.vertices.rows(), model->numVertices());
    EXPECT_TRUE(p.result.vertices.allFinite());
    EXPECT_GT(p.result.network_confidence, 0.5) << "person " << p.result.id;
  }
  // Click-to-add at a found person's centre runs the network on its crop.
  const StudioPerson added = win.doc->addPersonAt(win.doc->frame(0), persons[0].result.box.center);
  EXPECT_EQ(added.result.engine, "lidar-hmr");
  EXPECT_LT((added.result.joints.row(0) - persons[0].result.joints.row(0)).norm(), 0.3);
}
#endif

TEST(StudioGui, FailurePanelListsPersonsAndAChartClickSelectsOne) {
  const fs::path dir = tempDir("failures");
  Window win(dir);
  ASSERT_TRUE(win.open(kData / "scene", kData / "results"));
  hmr::studio::FailurePanel* panel = win.w->failurePanel();
  panel->refresh();
  std::size_t reconstructed = 0;
  for (const StudioPerson& p : win.doc->frame(0).persons)
    reconstructed += p.result.reconstructed ? 1 : 0;
  ASSERT_EQ(panel->rows(), reconstructed);
  ASSERT_EQ(panel->table()->rowCount(), static_cast<int>(reconstructed));
  // Sorted worst first: the MPERE column descends.
  for (int r = 1; r < panel->table()->rowCount(); ++r)
    EXPECT_GE(panel->table()->item(r - 1, 3)->data(Qt::DisplayRole).toDouble(),
              panel->table()->item(r, 3)->data(Qt::DisplayRole).toDouble());
  // Click the chart point of the last entry: that person is selected.
  const std::size_t e = panel->rows() - 1;
  const auto& s = panel->chart().series.at(0);
  const auto [px, py] = panel->chartImage().toPixel(s.x.at(e), s.y.at(e));
  const auto hit = panel->chartImage().nearest(panel->chart(), px, py, 0.5);
  ASSERT_TRUE(hit.has_value());
  const auto want = panel->entryPerson(hit->second);
  QWidget* chart = reinterpret_cast<QWidget*>(panel->chartView());
  QTest::mouseClick(chart, Qt::LeftButton, Qt::NoModifier,
                    QPoint(static_cast<int>(px), static_cast<int>(py)));
  EXPECT_EQ(win.w->currentFrame(), want.first);
  EXPECT_EQ(win.w->selectedPerson(), want.second);
}

TEST(StudioGui, LoadEveryFrameRunsOnAWorkerAndFillsThePanel) {
  const fs::path dir = tempDir("loadall");
  // Two copies of the fixture frame (no results): the engine runs on each, off the GUI thread.
  fs::create_directories(dir / "seq");
  fs::copy_file(kData / "scene" / "frame_000000.pcd", dir / "seq" / "a.pcd");
  fs::copy_file(kData / "scene" / "frame_000000.pcd", dir / "seq" / "b.pcd");
  Window win(dir);
  ASSERT_TRUE(win.open(dir / "seq", {}));
  EXPECT_FALSE(win.doc->isLoaded(1));
  int ticks = 0;
  QTimer timer;
  QObject::connect(&timer, &QTimer::timeout, [&] { ++ticks; });
  timer.start(50);
  win.w->startLoadAll();
  EXPECT_TRUE(win.w->loadingAll());
  ASSERT_TRUE(waitFor([&] { return !win.w->loadingAll() && win.doc->isLoaded(1); }, 300));
  EXPECT_GE(ticks, 3) << "the event loop ran while the frames were reconstructed";
  std::size_t total = 0;
  for (std::size_t f = 0; f < 2; ++f)
    for (const StudioPerson& p : win.doc->frame(f).persons) total += p.result.reconstructed ? 1 : 0;
  EXPECT_TRUE(waitFor([&] { return win.w->failurePanel()->rows() == total; }, 10))
      << win.w->failurePanel()->rows() << " rows for " << total << " persons";
}

TEST(StudioGui, LevelSliderShowsTheStoredHierarchyLevels) {
  const fs::path dir = tempDir("levels");
  Window win(dir);
  ASSERT_TRUE(win.open(kData / "scene", kData / "results"));
  win.w->selectPerson(1);
  auto* slider = win.w->findChild<QSlider*>("levelSlider");
  ASSERT_NE(slider, nullptr);
  const auto& h = win.doc->model().data().hierarchy;
  ASSERT_EQ(slider->maximum(), h.numLevels() - 1);
  const int k = win.w->sceneIndex(1);
  ASSERT_GE(k, 0);
  EXPECT_EQ(win.w->scene().persons[static_cast<std::size_t>(k)].vertices.rows(),
            win.doc->model().numVertices());
  for (int l : {3, 6}) {
    slider->setValue(l);
    const auto& layer = win.w->scene().persons[static_cast<std::size_t>(win.w->sceneIndex(1))];
    EXPECT_EQ(layer.vertices.rows(), h.level(l).num_vertices);
    EXPECT_EQ(layer.faces.rows(), h.level(l).faces.rows());
    EXPECT_EQ(layer.face_error.size(), static_cast<std::size_t>(h.level(l).faces.rows()));
    EXPECT_EQ(win.w->selectedPerson(), 1);
  }
  const QImage coarse = win.w->personView()->image();
  slider->setValue(0);
  EXPECT_NE(win.w->personView()->image(), coarse) << "the drawn mesh changed with the level";
}

TEST(StudioGui, ExportsPersonsMetricsAndViewImages) {
  const fs::path dir = tempDir("export");
  Window win(dir);
  ASSERT_TRUE(win.open(kData / "scene", kData / "results"));
  win.w->selectPerson(1);
  const StudioPerson& sp = win.person(1);
  ASSERT_TRUE(win.w->exportSelectedTo(dir / "one")) << win.w->lastError();
  const std::string stem = "frame_000000_person" + std::to_string(sp.result.id);
  const hmr::NpzArchive npz = hmr::readNpz(dir / "one" / (stem + ".npz"));
  EXPECT_EQ(npz.at("body_pose").shape, (std::vector<std::size_t>{1, 69}));
  EXPECT_EQ(npz.at("global_orient").shape, (std::vector<std::size_t>{1, 3}));
  EXPECT_EQ(npz.at("transl").shape, (std::vector<std::size_t>{1, 3}));
  EXPECT_NEAR(npz.at("body_pose").values<double>()[3], sp.result.params.pose(2, 0), 1e-12);
  const hmr::BodyParams json = hmr::readBodyParams(dir / "one" / (stem + ".json"));
  EXPECT_TRUE(json.pose.isApprox(sp.result.params.pose, 1e-9));
  EXPECT_EQ(hmr::readMesh(dir / "one" / (stem + ".obj")).vertices.rows(),
            win.doc->model().numVertices());
  EXPECT_TRUE(hmr::readJsonFile(dir / "one" / (stem + "_keypoints.json")).contains("joints"));
  ASSERT_TRUE(win.w->exportAllTo(dir / "all")) << win.w->lastError();
  std::ifstream csv(dir / "all" / "metrics.csv");
  std::string line;
  int lines = 0;
  while (std::getline(csv, line)) ++lines;
  EXPECT_EQ(lines, 1 + static_cast<int>(win.doc->frame(0).persons.size()));
  // An unwritable folder: a message, no crash.
  EXPECT_FALSE(win.w->exportAllTo("/proc/no/such/dir"));
  EXPECT_FALSE(win.w->lastError().empty());
  // View images: the rendered pixels of one view, and the window.
  ASSERT_TRUE(win.w->saveScreenshot(dir / "scene.png", win.w->sceneView()));
  ASSERT_TRUE(win.w->saveScreenshot(dir / "window.png"));
  const QImage scene(QString::fromStdString((dir / "scene.png").string()));
  EXPECT_EQ(scene.size(), win.w->sceneView()->size());
  EXPECT_GT(QImage(QString::fromStdString((dir / "window.png").string())).width(), scene.width());
}

TEST(StudioGui, RightClickOnASetJointResetsIt) {
  const fs::path dir = tempDir("reset");
  Window win(dir);
  ASSERT_TRUE(win.open(kData / "scene", kData / "results"));
  win.w->selectPerson(1);
  const int knee = *hmr::smplJointIndex("left_knee");
  const Eigen::Vector3d target =
      win.person(1).result.joints.row(knee).transpose() + Eigen::Vector3d(0.1, 0, 0.05);
  win.w->moveJoint(knee, target);
  ASSERT_TRUE(win.settle());
  ASSERT_TRUE(win.person(1).user_set[static_cast<std::size_t>(knee)]);
  hmr::studio::RenderView* view = win.w->personView();
  view->image();
  const auto px = view->renderer()->toPixel(0, win.person(1).keypoints.row(knee).transpose());
  ASSERT_TRUE(px.has_value());
  QMouseEvent press(QEvent::MouseButtonPress, QPointF(px->x(), px->y()), Qt::RightButton,
                    Qt::RightButton, Qt::NoModifier);
  QApplication::sendEvent(view, &press);
  ASSERT_TRUE(win.settle());
  EXPECT_FALSE(win.person(1).user_set[static_cast<std::size_t>(knee)])
      << "the right click reset the joint";
  EXPECT_EQ(win.w->session().history().size(), 2U);
  win.w->undo();
  EXPECT_TRUE(win.person(1).user_set[static_cast<std::size_t>(knee)]);
}

namespace {

// A generated 8-frame sequence of 3 walkers with results as `hmr run` writes them for a
// sequence (track_id per person), the engine's bodies being the true ones with the left arm
// wrong by the same rotations in every frame (what one correction propagated should fix).
struct Sequence {
  fs::path scene, results;
  std::map<std::pair<std::size_t, int>, hmr::BodyParams> truth;  // (frame, track)
};

Sequence writeSequence(const fs::path& dir) {
  hmr::builtinReaders();
  const hmr::BodyModel model = hmr::loadBodyModel(HMR_TEST_MODEL);
  hmr::SceneSynthOptions o;
  o.persons = 3;
  o.frames = 8;
  o.seed = 77;
  o.min_distance_m = 6;
  o.max_distance_m = 12;
  o.clutter = hmr::SceneClutter::kNone;
  Sequence s{dir / "scene", dir / "results", {}};
  hmr::writeScene(s.scene, model, nullptr, hmr::builtinSensor("hdl64e"), o);
  hmr::FrameSource source(s.scene, {});
  fs::create_directories(s.results);
  for (std::size_t i = 0; i < source.size(); ++i) {
    const hmr::Frame f = source.read(i);
    hmr::FrameResult r;
    r.id = source.ref(i).id;
    r.body_model = model.data().name;
    r.origin = f.cloud.origin;
    for (const hmr::PersonAnnotation& a : f.persons) {
      if (!a.params || !a.box) continue;
      s.truth[{i, a.id}] = *a.params;
      hmr::PersonResult p;
      p.id = a.id;
      p.track_id = a.id;
      p.reconstructed = true;
      p.params = *a.params;
      p.params.pose.row(16) += Eigen::RowVector3d(0.0, 0.0, 0.6);  // the left arm is wrong
      p.params.pose.row(18) += Eigen::RowVector3d(0.0, 0.5, 0.0);
      p.box = *a.box;
      p.num_points = a.num_points;
      p.person_score = 0.9;
      p.engine = "test";
      r.persons.push_back(p);
    }
    hmr::writeJsonFile(s.results / (r.id + ".json"), hmr::frameResultToJson(r));
  }
  return s;
}

}  // namespace

// The studio's sequence loop: correct one person's arm on the first frame, propagate it with
// the track panel's button (every frame is loaded first, on a worker), keyframes and the
// interpolation between them, split and merge a track, smooth a track over time, each one undo
// step; the strip shows the marks; the track is exported; the project keeps it all.
TEST(StudioGui, TracksPropagateKeyframesSplitMergeSmoothUndoAndExport) {
  const fs::path dir = tempDir("tracks");
  const Sequence seq = writeSequence(dir);
  Window win(dir);
  ASSERT_TRUE(win.open(seq.scene, seq.results));
  MainWindow& w = *win.w;
  hmr::studio::TrackPanel* panel = w.trackPanel();
  const hmr::BodyModel& model = win.doc->model();
  auto index = [&](std::size_t frame, int track) {
    const auto& persons = win.doc->frame(frame).persons;
    for (std::size_t i = 0; i < persons.size(); ++i)
      if (persons[i].result.track_id == track) return static_cast<int>(i);
    return -1;
  };
  auto person = [&](std::size_t frame, int track) -> const StudioPerson& {
    return win.doc->frame(frame).persons.at(static_cast<std::size_t>(index(frame, track)));
  };
  // The mean distance of the left elbow and wrist from the truth, for a body.
  auto armErrorOf = [&](const hmr::BodyParams& body, std::size_t frame, int track) {
    const hmr::JointPositions got = model.forward(body).joints;
    const hmr::JointPositions want = model.forward(seq.truth.at({frame, track})).joints;
    return ((got.row(18) - want.row(18)).norm() + (got.row(20) - want.row(20)).norm()) / 2;
  };
  auto armError = [&](std::size_t frame, int track) {
    return armErrorOf(person(frame, track).result.params, frame, track);
  };
  const int track = win.doc->frame(0).persons.at(0).result.track_id;
  ASSERT_GE(track, 0);
  w.selectPerson(index(0, track));
  EXPECT_TRUE(panel->selectedTrack().has_value());
  const hmr::JointPositions want0 = model.forward(seq.truth.at({0, track})).joints;
  for (int j : {18, 20}) w.moveJoint(j, want0.row(j).transpose());
  ASSERT_TRUE(win.settle());
  const std::size_t steps = w.session().history().size();

  // Propagate over the next 5 frames: the button loads the other frames first.
  panel->findChild<QSpinBox*>("propagateCount")->setValue(5);
  EXPECT_FALSE(win.doc->isLoaded(3));
  QTest::mouseClick(panel->button("propagateForward"), Qt::LeftButton);
  ASSERT_TRUE(waitFor([&] { return w.session().history().size() == steps + 1 && !w.busy(); }));
  std::map<std::size_t, double> engine_error;  // the engine's arm error per frame
  for (std::size_t f = 1; f < 8; ++f) {
    engine_error[f] = armErrorOf(person(f, track).reference, f, track);
    ASSERT_GT(engine_error[f], 0.05) << "the engine's arm is wrong, frame " << f;
  }
  for (std::size_t f = 1; f <= 5; ++f) {
    EXPECT_EQ(person(f, track).propagated_from, 0) << "frame " << f;
    EXPECT_LT(armError(f, track), 0.5 * engine_error[f]) << "frame " << f;
  }
  EXPECT_EQ(person(6, track).propagated_from, -1);
  const auto& cells = panel->strip()->cells();
  ASSERT_EQ(cells.size(), 8U);
  for (std::size_t f = 1; f <= 5; ++f) EXPECT_TRUE(cells[f].propagated) << f;
  EXPECT_FALSE(cells[6].propagated);
  w.undo();
  ASSERT_TRUE(win.settle());
  for (std::size_t f = 1; f <= 5; ++f) {
    EXPECT_NEAR(armError(f, track), engine_error[f], 1e-9) << "undone in one step, frame " << f;
    EXPECT_FALSE(panel->strip()->cells()[f].propagated);
  }
  w.redo();
  ASSERT_TRUE(win.settle());
  for (std::size_t f = 1; f <= 5; ++f) EXPECT_LT(armError(f, track), 0.5 * engine_error[f]);

  // Keyframes on frames 0 and 7 (7 corrected by hand), the frames between interpolated.
  w.goToFrame(0);
  w.selectPerson(index(0, track));
  QTest::mouseClick(panel->button("keyframe"), Qt::LeftButton);
  w.goToFrame(7);
  w.selectPerson(index(7, track));
  const hmr::JointPositions want7 = model.forward(seq.truth.at({7, track})).joints;
  for (int j : {18, 20}) w.moveJoint(j, want7.row(j).transpose());
  QTest::mouseClick(panel->button("keyframe"), Qt::LeftButton);
  ASSERT_TRUE(win.settle());
  EXPECT_TRUE(panel->strip()->cells()[0].keyframe);
  EXPECT_TRUE(panel->strip()->cells()[7].keyframe);
  const std::size_t before_interpolation = w.session().history().size();
  QTest::mouseClick(panel->button("interpolate"), Qt::LeftButton);
  ASSERT_TRUE(win.settle());
  EXPECT_EQ(w.session().history().size(), before_interpolation + 1);
  for (std::size_t f = 1; f <= 6; ++f) {
    EXPECT_LT(armError(f, track), 0.5 * engine_error[f]) << "interpolated, frame " << f;
    EXPECT_TRUE(person(f, track).user_set[20]);
  }
  EXPECT_FALSE(person(6, track).user_set[16]) << "only the joints the keyframes corrected";
  w.undo();
  ASSERT_TRUE(win.settle());
  EXPECT_EQ(person(6, track).userSetCount(), 0) << "interpolation undone";

  // Split the track at frame 4, merge it back; undo both.
  const std::size_t tracks = w.session().tracks().size();
  w.goToFrame(4);
  w.selectPerson(index(4, track));
  QTest::mouseClick(panel->button("split"), Qt::LeftButton);
  ASSERT_EQ(w.session().tracks().size(), tracks + 1);
  ASSERT_GE(w.selectedPerson(), 0);
  const int split =
      win.doc->frame(4).persons.at(static_cast<std::size_t>(w.selectedPerson())).result.track_id;
  ASSERT_GE(split, 0);
  EXPECT_NE(split, track);
  EXPECT_FALSE(panel->strip()->cells()[3].present) << "the strip shows the new track";
  EXPECT_TRUE(panel->strip()->cells()[4].present);
  w.goToFrame(2);
  w.selectPerson(index(2, track));
  ASSERT_TRUE(w.mergeSelectedTrackWith(split)) << w.lastError();
  EXPECT_EQ(w.session().tracks().size(), tracks);
  EXPECT_FALSE(w.mergeSelectedTrackWith(track)) << "a track with itself";
  EXPECT_NE(w.lastError().find("the same track"), std::string::npos) << w.lastError();
  w.undo();
  EXPECT_EQ(w.session().tracks().size(), tracks + 1) << "merge undone";
  w.undo();
  EXPECT_EQ(w.session().tracks().size(), tracks) << "split undone";
  EXPECT_GE(index(6, track), 0);

  // Smooth another track (no corrections there): the fits run on a worker (the window stays
  // responsive and shows progress), then one undo step; its bodies, smooth already (the
  // generator's motion with a constant arm error), are fitted to their points: the arm comes
  // closer to the truth; undo restores the engine's bodies.
  int other = -1;
  for (const StudioPerson& p : win.doc->frame(0).persons)
    if (p.result.track_id != track && p.result.track_id >= 0) other = p.result.track_id;
  ASSERT_GE(other, 0);
  w.goToFrame(0);
  w.selectPerson(index(0, other));
  std::map<std::size_t, hmr::JointPositions> engine_joints;
  double arm_before = 0;
  for (std::size_t f = 0; f < 8; ++f)
    if (index(f, other) >= 0) {
      engine_joints[f] = person(f, other).result.joints;
      arm_before += armError(f, other);
    }
  ASSERT_GE(engine_joints.size(), 3U);
  QTest::mouseClick(panel->button("smoothTrack"), Qt::LeftButton);
  EXPECT_TRUE(w.busy()) << "the fits run on the worker";
  ASSERT_TRUE(win.settle());
  EXPECT_NE(w.session().undoText().find("Smooth track"), std::string::npos)
      << w.session().undoText();
  double arm_after = 0;
  for (const auto& [f, joints] : engine_joints) {
    EXPECT_TRUE(person(f, other).edited) << f;
    EXPECT_LT((person(f, other).result.joints - joints).rowwise().norm().mean(), 0.08) << f;
    arm_after += armError(f, other);
  }
  std::printf("smoothed track %d: arm error %.1f -> %.1f mm\n", other,
              1e3 * arm_before / static_cast<double>(engine_joints.size()),
              1e3 * arm_after / static_cast<double>(engine_joints.size()));
  EXPECT_LT(arm_after, arm_before);
  w.undo();
  ASSERT_TRUE(win.settle());
  for (const auto& [f, joints] : engine_joints)
    EXPECT_TRUE(person(f, other).result.joints.isApprox(joints)) << "undone, frame " << f;

  // Export: the AMASS-layout npz holds one row per frame of the track.
  w.goToFrame(0);
  w.selectPerson(index(0, track));
  ASSERT_EQ(w.selectedPerson(), index(0, track));
  ASSERT_EQ(person(0, track).result.track_id, track);
  ASSERT_TRUE(w.exportSelectedTrackTo(dir / "export")) << w.lastError();
  const hmr::NpzArchive npz = hmr::readNpz(dir / "export" / fmt::format("track_{}.npz", track),
                                           [](const std::string& key) { return key != "gender"; });
  EXPECT_EQ(npz.at("poses").shape, (std::vector<std::size_t>{8, 72}));
  EXPECT_TRUE(fs::exists(dir / "export" / fmt::format("track_{}.bvh", track)));

  // The project keeps the propagation and the keyframes.
  ASSERT_TRUE(w.saveProject(dir / "project.json"));
  auto doc2 = makeDocument();
  doc2->loadProject(dir / "project.json");
  const hmr::studio::StudioFrame f0 = doc2->loadFrame(0), f3 = doc2->loadFrame(3);
  auto of = [&](const hmr::studio::StudioFrame& f) {
    for (const StudioPerson& p : f.persons)
      if (p.result.track_id == track) return p;
    throw std::runtime_error("no person of the track");
  };
  EXPECT_TRUE(of(f0).keyframe);
  EXPECT_EQ(of(f3).propagated_from, 0);
}

int main(int argc, char** argv) {
  QApplication app(argc, argv);
  QApplication::setOrganizationName("lidar-hmr-tests");
  QApplication::setApplicationName("hmr-studio-gui-test");
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}

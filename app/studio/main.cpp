// hmr-studio: the desktop application (Qt 5 + the VTK scene layer).
//   hmr-studio [INPUT] [--results DIR] [--project FILE] [--engine NAME] [--screenshot FILE.png]
#include <fmt/format.h>

#include <QApplication>
#include <QCommandLineParser>
#include <QDockWidget>
#include <QMessageBox>
#include <QStandardPaths>
#include <QTimer>
#include <chrono>
#include <cstdio>
#include <filesystem>

#include "document.h"
#include "failure_panel.h"
#include "hmr/body/model_npz.h"
#include "hmr/plugins/builtin_readers.h"
#include "main_window.h"
#include "render_view.h"
#include "resources.h"

int main(int argc, char** argv) {
  QApplication app(argc, argv);
  QApplication::setOrganizationName("lidar-hmr");
  QApplication::setApplicationName("hmr-studio");
  QApplication::setApplicationVersion(HMR_VERSION);
  QCommandLineParser parser;
  parser.setApplicationDescription(
      "HMR Studio: open a LiDAR scene, inspect every reconstructed person, correct keypoints, "
      "refit and save the annotation.");
  parser.addHelpOption();
  parser.addVersionOption();
  parser.addPositionalArgument("input", "A frame, a sequence folder or a dataset folder");
  const QCommandLineOption results({"r", "results"}, "Results folder of hmr run", "DIR");
  const QCommandLineOption project("project", "Open an annotation project (JSON)", "FILE");
  const QCommandLineOption model(
      "model", "Body model .npz (default: the built OpenBody; $HMR_MODEL)", "FILE");
  const QCommandLineOption prior("prior", "Pose prior .npz (default: resources/pose_prior.npz)",
                                 "FILE");
  const QCommandLineOption screenshot("screenshot", "Open, render, save the window as PNG and exit",
                                      "FILE");
  const QCommandLineOption person("person", "With --screenshot: select the person with this id",
                                  "ID");
  const QCommandLineOption recovery(
      "recovery", "Autosave (recovery) file (default: in the app data folder)", "FILE");
  const QCommandLineOption restore("restore", "Restore the recovery file: ask (default), yes, no",
                                   "MODE", "ask");
  const QCommandLineOption user("user", "Name stored as who changed a person", "NAME");
  const QCommandLineOption show(
      "show", "With --screenshot: the panel in front: persons (default), failures or tracks",
      "PANEL", "persons");
  const QCommandLineOption load_all(
      "load-all", "Load every frame in turn (as playback does), print the times and exit");
  const QCommandLineOption engine(
      "engine",
      "Engine for frames without results and for added persons: auto (lidar-hmr when the learned "
      "engine's weights are found, else smplify-cloud), lidar-hmr, lidar-hmr+fit or smplify-cloud",
      "NAME", "auto");
  const QCommandLineOption weights(
      "weights", "The learned engine's weights (default resources/lidar_hmr.pt; $HMR_WEIGHTS)",
      "FILE");
  const QCommandLineOption verifier(
      "verifier", "Person verifier JSON (default: resources/person_verifier.json; none: off)",
      "FILE");
  parser.addOptions({engine, weights, verifier, results, project, model, prior, screenshot, person,
                     recovery, restore, user, load_all, show});
  parser.process(app);

  std::shared_ptr<hmr::studio::Document> doc;
  try {
    hmr::builtinReaders();
    const std::filesystem::path model_path =
        hmr::app::resolveModelPath(parser.value(model).toStdString());
    auto body = std::make_shared<const hmr::BodyModel>(hmr::loadBodyModel(model_path));
    std::shared_ptr<const hmr::PosePrior> pose;
    const std::filesystem::path prior_path =
        hmr::app::resolvePosePriorPath(parser.value(prior).toStdString());
    pose = std::make_shared<const hmr::PosePrior>(hmr::PosePrior::load(prior_path));
    hmr::studio::DocumentOptions options;
    if (parser.isSet(user))
      options.user = parser.value(user).toStdString();
    else if (const char* u = std::getenv("USER"))
      options.user = u;
    if (auto v = hmr::app::loadVerifier(parser.value(verifier).toStdString()))
      options.verifier = std::make_shared<const hmr::PersonVerifier>(std::move(*v));
#ifdef HMR_HAVE_NET
    hmr::app::registerNetworkLoader();
#endif
    const std::filesystem::path weights_path = parser.value(weights).toStdString();
    options.pipeline.engine =
        hmr::app::resolveEngine(parser.value(engine).toStdString(), weights_path);
    options.network = hmr::app::loadNetwork(options.pipeline.engine, model_path, weights_path);
    doc = std::make_shared<hmr::studio::Document>(body, pose, options);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hmr-studio: error: %s\n", e.what());
    return 1;
  }
  std::filesystem::path recovery_file = parser.value(recovery).toStdString();
  if (recovery_file.empty()) {
    const QString dir = QStandardPaths::writableLocation(QStandardPaths::AppDataLocation);
    std::error_code ec;
    std::filesystem::create_directories(dir.toStdString(), ec);
    recovery_file = std::filesystem::path(dir.toStdString()) / "recovery.json";
  }
  const auto start = std::chrono::steady_clock::now();
  hmr::studio::MainWindow window(doc, recovery_file);
  const QStringList args = parser.positionalArguments();
  const bool shot = parser.isSet(screenshot);
  // Scripted runs never wait on a dialog: errors are printed and the exit code says so.
  if (shot || parser.isSet(load_all)) window.setInteractive(false);
  window.show();

  bool opened = false;
  // A recovery file from a session that did not end cleanly: offer it.
  if (std::filesystem::exists(recovery_file) && parser.value(restore) != "no") {
    const bool yes =
        parser.value(restore) == "yes" ||
        (!shot && QMessageBox::question(&window, "Restore",
                                        "HMR Studio did not close cleanly. Restore the "
                                        "unsaved corrections?") == QMessageBox::Yes);
    if (yes) opened = window.openRecovery(recovery_file);
  }
  auto failed = [&] {
    std::fprintf(stderr, "hmr-studio: error: %s\n", window.lastError().c_str());
    return 1;
  };
  if (!opened && parser.isSet(project)) {
    opened = window.openProject(parser.value(project).toStdString());
    if (!opened && !window.interactive()) return failed();
  } else if (!opened && !args.empty()) {
    opened = window.openInput(args.front().toStdString(), parser.value(results).toStdString());
    if (!opened && !window.interactive()) return failed();
  }
  if (parser.isSet(load_all) && opened) {
    // Every frame in turn: the time to the first frame shown and to the last.
    double first_s = -1;
    QObject::connect(&window, &hmr::studio::MainWindow::frameReady, &window, [&](std::size_t i) {
      const double s =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      if (first_s < 0) first_s = s;
      if (i + 1 < doc->frameCount()) {
        QTimer::singleShot(0, [&window, i] { window.goToFrame(i + 1); });
        return;
      }
      std::printf(
          "loaded %zu frames in %.2f s (first frame shown after %.2f s since the window opened)\n",
          doc->frameCount(), s, first_s);
      QApplication::quit();
    });
    if (doc->isLoaded(window.currentFrame()))
      QTimer::singleShot(0, [&] { emit window.frameReady(0); });
    QApplication::exec();
    return 0;
  }
  if (!shot) return QApplication::exec();

  // --screenshot: wait for the first frame, select a person, render, save, exit.
  if (!opened) {
    std::fprintf(stderr, "hmr-studio: error: --screenshot needs an INPUT or --project\n");
    return 1;
  }
  const std::filesystem::path out = parser.value(screenshot).toStdString();
  const int want = parser.isSet(person) ? parser.value(person).toInt() : -1;
  int code = 1;
  auto finish = [&] {
    const auto& persons = doc->frame(window.currentFrame()).persons;
    int pick = persons.empty() ? -1 : 0;
    for (std::size_t i = 0; i < persons.size(); ++i) {
      if (persons[i].result.id == want) pick = static_cast<int>(i);
    }
    window.selectPerson(pick);
    const QString panel = parser.value(show);
    if (panel == "failures" || panel == "tracks") {  // every frame loaded, the panel in front
      window.startLoadAll();
      while (window.loadingAll()) QApplication::processEvents(QEventLoop::AllEvents, 50);
      QApplication::processEvents();
      if (auto* dock = window.findChild<QDockWidget*>(panel + "Dock")) dock->raise();
      window.failurePanel()->refresh();
      window.selectPerson(pick);
    }
    QApplication::processEvents();
    code = window.saveScreenshot(out) ? 0 : 1;
    if (code == 0) std::printf("wrote %s\n", out.string().c_str());
    QApplication::quit();
  };
  if (doc->frameCount() > 0 && doc->isLoaded(window.currentFrame())) {
    QTimer::singleShot(0, finish);
  } else {
    QObject::connect(&window, &hmr::studio::MainWindow::frameReady, &window,
                     [&] { QTimer::singleShot(0, finish); });
  }
  QTimer::singleShot(300000, [&] {
    std::fprintf(stderr, "hmr-studio: error: the frame did not load within 5 minutes\n");
    QApplication::exit(1);
  });
  QApplication::exec();
  return code;
}

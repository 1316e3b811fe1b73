// hmr: the LiDAR-HMR Studio command line.
#include <fmt/format.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string_view>

#include "commands.h"
#include "hmr/core/error.h"
#include "hmr/core/log.h"
#include "hmr/plugins/builtin_readers.h"

namespace {

// `hmr train|infer|eval ...` runs `hmr-net train|infer|eval ...` from the same folder: libtorch's
// start-up (about 1 s of static initialisation) stays out of every other command. So do
// `hmr run` and `hmr demo` with a learned engine (needsNetwork).
[[noreturn]] void runTrainer(char** argv) {
  std::error_code ec;
  const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", ec);
  const std::filesystem::path trainer =
      (ec ? std::filesystem::path(argv[0]) : self).parent_path() / "hmr-net";
  ::execv(trainer.c_str(), argv);
  std::fprintf(
      stderr,
      "hmr: error: cannot run %s (%s); it is built with the learned engine (HMR_BUILD_NET)\n",
      trainer.c_str(), std::strerror(errno));
  std::exit(1);
}

// `hmr run`, `hmr demo` and `hmr render` (without --results) with a learned engine (--engine
// lidar-hmr or lidar-hmr+fit, or the default "auto" when weights are found) need libtorch: they
// run in hmr-net too.
bool needsNetwork(int argc, char** argv) {
#ifdef HMR_HAVE_NET
  if (argc < 2 || (std::string_view(argv[1]) != "run" && std::string_view(argv[1]) != "demo" &&
                   std::string_view(argv[1]) != "render"))
    return false;
  std::string engine = "auto";
  std::filesystem::path weights;
  for (int i = 2; i < argc; ++i) {
    const std::string_view a = argv[i];
    if (a == "--help" || a == "-h") return false;
    // hmr render --results draws bodies made earlier: no engine runs.
    if (std::string_view(argv[1]) == "render" &&
        (a == "--results" || a.rfind("--results=", 0) == 0))
      return false;
    for (const std::string_view flag : {"--engine", "--weights"}) {
      std::string value;
      if (a == flag && i + 1 < argc) {
        value = argv[i + 1];
      } else if (a.size() > flag.size() && a.substr(0, flag.size()) == flag &&
                 a[flag.size()] == '=') {
        value = std::string(a.substr(flag.size() + 1));
      } else {
        continue;
      }
      if (flag == "--engine")
        engine = value;
      else
        weights = value;
    }
  }
  try {
    return hmr::cli::resolveEngine(engine, weights) != hmr::PersonEngine::kSmplifyCloud;
  } catch (const hmr::InputError&) {
    return false;  // the command's own parsing reports the bad value
  }
#else
  (void)argc;
  (void)argv;
  return false;
#endif
}

}  // namespace

int main(int argc, char** argv) {
  if (argc > 1 &&
      (std::string_view(argv[1]) == "train" || std::string_view(argv[1]) == "infer" ||
       std::string_view(argv[1]) == "eval" || std::string_view(argv[1]) == "annotate-sim" ||
       std::string_view(argv[1]) == "train-verifier" ||
       std::string_view(argv[1]) == "eval-verifier"))
    runTrainer(argv);
  if (needsNetwork(argc, argv)) runTrainer(argv);
  hmr::builtinReaders();  // every command reads frames through ReaderRegistry::global()
  // Warnings print as "hmr: warning: ..."; on a terminal the line is cleared first, so one
  // does not run into a progress bar (which redraws on the next line).
  if (::isatty(STDERR_FILENO) != 0) hmr::logger().set_pattern("\r\033[K%n: %l: %v");
  CLI::App app{"hmr: recover 3D human body meshes from sparse LiDAR point clouds"};
  app.require_subcommand(1);
  hmr::cli::addBodyCommand(app);
  hmr::cli::addBuildModelCommand(app);
  hmr::cli::addDemoCommand(app);
  hmr::cli::addSynthCommand(app);
#ifdef HMR_HAVE_NET
  app.add_subcommand("train-verifier",
                     "Train the person verifier (hmr train-verifier --help; runs hmr-net)");
  app.add_subcommand("eval-verifier",
                     "The person verifier's calibration and recall on unseen generated scenes "
                     "(hmr eval-verifier --help; runs hmr-net)");
#else
  hmr::cli::addVerifierCommands(app);
#endif
  hmr::cli::addFitCommand(app);
  hmr::cli::addRunCommand(app);
  hmr::cli::addMergeCommand(app);
  hmr::cli::addExportTracksCommand(app);
  hmr::cli::addPathsCommand(app);
  app.add_subcommand("train", "Train the learned engine (hmr train --help; runs hmr-net)");
  app.add_subcommand("infer", "The learned engine on one crop (hmr infer --help; runs hmr-net)");
  app.add_subcommand("eval",
                     "The paper's table on a person dataset (hmr eval --help; runs hmr-net)");
  app.add_subcommand("annotate-sim",
                     "The simulated annotator: corrections and refits as the studio makes them "
                     "(hmr annotate-sim --help; runs hmr-net)");
#ifdef HMR_HAVE_RENDER
  hmr::cli::addRenderCommand(app);
#endif
  return hmr::cli::runCommandLine(app, argc, argv);
}

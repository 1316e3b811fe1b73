// hmr: the LiDAR-HMR Studio command line.
#include <fmt/format.h>
#include <unistd.h>

#include <cstdio>

#include "commands.h"
#include "hmr/core/error.h"
#include "hmr/core/log.h"
#include "hmr/plugins/builtin_readers.h"

int main(int argc, char** argv) {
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
  hmr::cli::addFitCommand(app);
  hmr::cli::addRunCommand(app);
#ifdef HMR_HAVE_NET
  hmr::cli::addTrainCommand(app);
#endif
#ifdef HMR_HAVE_RENDER
  hmr::cli::addRenderCommand(app);
#endif
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const hmr::Error& e) {
    std::fprintf(stderr, "hmr: error: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hmr: unexpected error: %s\n", e.what());
    return 2;
  }
  return 0;
}

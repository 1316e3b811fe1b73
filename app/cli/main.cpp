// hmr: the LiDAR-HMR Studio command line.
#include <fmt/format.h>

#include <cstdio>

#include "commands.h"
#include "hmr/core/error.h"

int main(int argc, char** argv) {
  CLI::App app{"hmr: recover 3D human body meshes from sparse LiDAR point clouds"};
  app.require_subcommand(1);
  hmr::cli::addBodyCommand(app);
  hmr::cli::addBuildModelCommand(app);
  hmr::cli::addDemoCommand(app);
  hmr::cli::addSynthCommand(app);
  hmr::cli::addFitCommand(app);
  hmr::cli::addRunCommand(app);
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

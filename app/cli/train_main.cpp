// hmr-train: `hmr train`, in an executable of its own (the only one that loads libtorch).
#include <cstdio>

#include "commands.h"
#include "hmr/core/error.h"

int main(int argc, char** argv) {
  CLI::App app{"hmr train: train the learned engine (LiDAR-HMR)"};
  app.require_subcommand(1);
  hmr::cli::addTrainCommand(app);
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

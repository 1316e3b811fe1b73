// hmr-train: `hmr train`, in an executable of its own (the only one that loads libtorch).
#include "commands.h"

int main(int argc, char** argv) {
  CLI::App app{"hmr train: train the learned engine (LiDAR-HMR)"};
  app.require_subcommand(1);
  hmr::cli::addTrainCommand(app);
  return hmr::cli::runCommandLine(app, argc, argv);
}

// hmr-net: `hmr train`, `hmr infer` and `hmr eval`, and `hmr run` / `hmr demo` with a learned
// engine, in an executable of its own (the only one that loads libtorch).
#include "commands.h"
#include "hmr/plugins/builtin_readers.h"

int main(int argc, char** argv) {
  CLI::App app{"hmr train / infer / eval: the learned engine (LiDAR-HMR)"};
  app.require_subcommand(1);
  hmr::builtinReaders();
  hmr::cli::addTrainCommand(app);
  hmr::cli::addNetCommands(app);
  hmr::cli::addAnnotateCommand(app);
  hmr::cli::addVerifierCommands(app);
  hmr::cli::addRunCommand(app);
  hmr::cli::addDemoCommand(app);
#ifdef HMR_HAVE_RENDER
  hmr::cli::addRenderCommand(app);  // without --results, with the learned engine
#endif
  hmr::cli::registerNetworkLoader();
  return hmr::cli::runCommandLine(app, argc, argv);
}

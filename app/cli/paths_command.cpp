// hmr paths: where the programs find their resources (flag-less: the environment, the install
// prefix's share/lidar-hmr-studio/, the source tree), so a user sees what a command will load.
#include <fmt/format.h>

#include "commands.h"

namespace hmr::cli {

void addPathsCommand(CLI::App& app) {
  CLI::App* cmd = app.add_subcommand(
      "paths", "Where the body model, pose prior, weights, verifier and assets are found");
  cmd->callback([] {
    const auto show = [](const char* what, const std::function<std::filesystem::path()>& find) {
      try {
        fmt::print("{:<12} {}\n", what, find().string());
      } catch (const InputError& e) {
        fmt::print("{:<12} none ({})\n", what, e.what());
      }
    };
    show("body model", [] { return resolveModelPath({}); });
    show("pose prior", [] { return resolvePosePriorPath({}); });
    show("weights", [] { return app::resolveWeightsPath({}); });
    show("verifier", [] { return app::resolveVerifierPath({}); });
    const std::filesystem::path assets = defaultAssetsDir();
    std::error_code ec;
    fmt::print(
        "{:<12} {} ({})\n", "assets", assets.string(),
        std::filesystem::is_directory(assets, ec) ? "present" : "missing: procedural poses only");
  });
}

}  // namespace hmr::cli

// runCommandLine: the hmr commands' shared error reporting (commands.h).
#include <cstdio>

#include "commands.h"

namespace hmr::cli {

int runCommandLine(CLI::App& app, int argc, char** argv) {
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

void addEngineOptions(CLI::App* cmd, std::string& engine, std::filesystem::path& weights,
                      const std::string& when) {
  cmd->add_option("--engine", engine,
                  when +
                      "auto (lidar-hmr when the learned engine's weights are found, else "
                      "smplify-cloud), lidar-hmr+fit (the network, then Smplify-Cloud from it), "
                      "lidar-hmr (the network alone: 3x faster, MPVPE 0.7 cm worse) or "
                      "smplify-cloud (points and keypoints)")
      ->check(CLI::IsMember({"auto", "lidar-hmr+fit", "lidar-hmr", "smplify-cloud"}))
      ->capture_default_str();
  cmd->add_option("--weights", weights,
                  "The learned engine's weights (default resources/lidar_hmr.pt; $HMR_WEIGHTS)");
}

}  // namespace hmr::cli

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

}  // namespace hmr::cli

#include <unistd.h>

#include <cstdlib>

#include "commands.h"
#include "hmr/core/error.h"

namespace hmr::cli {

std::filesystem::path resolveModelPath(const std::filesystem::path& explicit_path) {
  if (!explicit_path.empty()) return explicit_path;
  if (const char* env = std::getenv("HMR_MODEL"); env != nullptr && *env != '\0') return env;
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const std::filesystem::path beside =
        exe.parent_path().parent_path() / "resources" / "openbody.npz";
    if (std::filesystem::is_regular_file(beside, ec)) return beside;
  }
  const std::filesystem::path built = HMR_DEFAULT_MODEL;
  if (std::filesystem::is_regular_file(built, ec)) return built;
  throw InputError(
      "no body model found: build the default OpenBody model with `cmake --build build --target "
      "openbody` (or `hmr build-model --out FILE.npz`), or pass --model FILE.npz / set HMR_MODEL");
}

std::filesystem::path defaultAssetsDir() {
  if (const char* env = std::getenv("HMR_MAKEHUMAN_DIR"); env != nullptr && *env != '\0')
    return env;
  return HMR_DEFAULT_ASSETS;
}

}  // namespace hmr::cli

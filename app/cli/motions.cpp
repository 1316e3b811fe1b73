// The generator's motion clips: the shared CMU and MakeHuman clips by default. A clone without
// ../shared has none; the generator then says so once and uses its procedural poses.
#include <fmt/format.h>

#include "commands.h"
#include "hmr/core/progress.h"
#include "hmr/sim/pose_sampler.h"

namespace hmr::cli {

MotionLibrary loadMotionsOrProcedural(const std::filesystem::path& explicit_dir,
                                      const BodyModel& model, bool quiet) {
  const std::filesystem::path dir =
      explicit_dir.empty() ? defaultAssetsDir() / "motions" : explicit_dir;
  std::error_code ec;
  if (explicit_dir.empty() && !std::filesystem::is_directory(dir, ec)) {
    fmt::print(
        "motions: no clip folder at {} (set HMR_MAKEHUMAN_DIR or pass --motions): "
        "procedural poses only\n",
        dir.string());
    return {};
  }
  ProgressBar bar(!quiet);
  MotionLibrary lib = MotionLibrary::load(dir, model, bar.callback());
  bar.finish();
  fmt::print("motions: {} clips, {} frames from {}\n", lib.clips().size(), lib.totalFrames(),
             dir.string());
  return lib;
}

}  // namespace hmr::cli

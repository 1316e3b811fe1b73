// Resources, engines and crops, found the same way by every program (resources.h).
#include "resources.h"

#include <fmt/format.h>

#include <cstdio>
#include <cstdlib>

#include "hmr/core/error.h"
#include "hmr/frame/reader.h"

namespace hmr::app {

std::filesystem::path resolveResource(const std::filesystem::path& explicit_path,
                                      const char* env_var, const char* file_name,
                                      const std::filesystem::path& fallback, const char* missing) {
  if (!explicit_path.empty()) return explicit_path;
  if (const char* env = std::getenv(env_var); env != nullptr && *env != '\0') return env;
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    // Installed (cmake --install): PREFIX/bin/hmr and PREFIX/share/lidar-hmr-studio/; or a
    // resources/ folder beside the executables' bin/.
    const std::filesystem::path prefix = exe.parent_path().parent_path();
    for (const std::filesystem::path& beside :
         {prefix / "share" / "lidar-hmr-studio" / file_name, prefix / "resources" / file_name}) {
      if (std::filesystem::is_regular_file(beside, ec)) return beside;
    }
  }
  if (std::filesystem::is_regular_file(fallback, ec)) return fallback;
  throw InputError(missing);
}

std::vector<Eigen::Vector3f> readCropPoints(const std::filesystem::path& path) {
  const Frame frame = ReaderRegistry::global().read(path);
  std::vector<Eigen::Vector3f> out = frame.cloud.points;
  if (!frame.cloud.origin.isZero()) {
    for (Eigen::Vector3f& p : out) p = (frame.cloud.origin + p.cast<double>()).cast<float>();
  }
  return out;
}

std::filesystem::path resolveModelPath(const std::filesystem::path& explicit_path) {
  return resolveResource(
      explicit_path, "HMR_MODEL", "openbody.npz", HMR_DEFAULT_MODEL,
      "no body model found: build the default OpenBody model with `cmake --build build --target "
      "openbody` (or `hmr build-model --out FILE.npz`), or pass --model FILE.npz / set HMR_MODEL");
}

std::filesystem::path resolvePosePriorPath(const std::filesystem::path& explicit_path) {
  return resolveResource(
      explicit_path, "HMR_POSE_PRIOR", "pose_prior.npz", HMR_SOURCE_RESOURCES "/pose_prior.npz",
      "no pose prior found: pass --prior FILE.npz or make one with `hmr train-pose-prior`");
}

std::filesystem::path resolveWeightsPath(const std::filesystem::path& explicit_path) {
  return resolveResource(explicit_path, "HMR_WEIGHTS", "lidar_hmr.pt",
                         HMR_SOURCE_RESOURCES "/lidar_hmr.pt",
                         "no LiDAR-HMR weights found: train them with `hmr train --config "
                         "resources/train.json` and pass --weights RUN/weights.pt (or set "
                         "HMR_WEIGHTS)");
}

std::optional<PersonVerifier> loadVerifier(const std::filesystem::path& explicit_path) {
  if (explicit_path == "none") return std::nullopt;
  return PersonVerifier::load(resolveVerifierPath(explicit_path));
}

std::filesystem::path resolveVerifierPath(const std::filesystem::path& explicit_path) {
  return resolveResource(
      explicit_path, "HMR_VERIFIER", "person_verifier.json",
      HMR_SOURCE_RESOURCES "/person_verifier.json",
      "no person verifier found: train one with `hmr train-verifier --out FILE.json` and pass "
      "--verifier FILE.json (or set HMR_VERIFIER), or pass --verifier none");
}

PersonEngine resolveEngine(const std::string& name, const std::filesystem::path& weights) {
  if (name == "smplify-cloud") return PersonEngine::kSmplifyCloud;
  if (name == "lidar-hmr") return PersonEngine::kLidarHmr;
  if (name == "lidar-hmr+fit") return PersonEngine::kLidarHmrFit;
  if (name != "auto")
    throw InputError(fmt::format(
        "--engine '{}': expected auto, lidar-hmr+fit, lidar-hmr or smplify-cloud", name));
#ifdef HMR_HAVE_NET
  try {
    resolveWeightsPath(weights);
    return PersonEngine::kLidarHmr;  // the fastest; lidar-hmr+fit is the most accurate (README)
  } catch (const InputError&) {
  }
#else
  (void)weights;
#endif
  return PersonEngine::kSmplifyCloud;
}

namespace {
NetworkLoader& loaderSlot() {
  static NetworkLoader loader;
  return loader;
}
}  // namespace

void setNetworkLoader(NetworkLoader loader) {
  loaderSlot() = std::move(loader);
}

BodyNetwork loadNetwork(PersonEngine engine, const std::filesystem::path& model,
                        const std::filesystem::path& weights) {
  if (engine == PersonEngine::kSmplifyCloud) return {};
  if (!loaderSlot())
    throw InputError(
        fmt::format("engine {} runs in hmr-net, which this build lacks "
                    "(configure with HMR_BUILD_NET=ON)",
                    engineName(engine)));
  return loaderSlot()(resolveModelPath(model), resolveWeightsPath(weights));
}

std::filesystem::path defaultAssetsDir() {
  if (const char* env = std::getenv("HMR_MAKEHUMAN_DIR"); env != nullptr && *env != '\0')
    return env;
  return HMR_DEFAULT_ASSETS;
}

}  // namespace hmr::app

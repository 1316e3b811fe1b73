#pragma once
// The `hmr` subcommands. Each registers its options on the CLI11 app and runs as a callback;
// failures throw hmr::Error, which main() reports.
#include <CLI/CLI.hpp>
#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <string>

#include "hmr/core/error.h"
#include "hmr/scene/batch.h"
#include "hmr/scene/verify.h"

namespace hmr {
class MotionLibrary;  // hmr/sim/pose_sampler.h
}

namespace hmr::cli {

void addBodyCommand(CLI::App& app);
void addBuildModelCommand(CLI::App& app);
void addDemoCommand(CLI::App& app);
void addSynthCommand(CLI::App& app);
void addTrainVerifierCommand(CLI::App& app);  // hmr train-verifier (in synth_command.cpp)
void addFitCommand(CLI::App& app);  // fit and train-pose-prior
void addRunCommand(CLI::App& app);
void addTrainCommand(CLI::App& app);  // hmr train (the learned engine)
void addNetCommands(CLI::App& app);   // hmr infer, hmr eval (the learned engine)
void addAnnotateCommand(CLI::App& app);  // hmr annotate-sim (the simulated annotator; in hmr-net)
void registerNetworkLoader();          // hmr-net: the learned engine for hmr run / hmr demo
void addRenderCommand(CLI::App& app);  // when built with the scene layer (HMR_HAVE_RENDER)
// The pose prior ($HMR_POSE_PRIOR; default resources/pose_prior.npz).
// Parses and runs `app`; errors print as "hmr: error: ..." (exit 1; 2 for unexpected ones).
int runCommandLine(CLI::App& app, int argc, char** argv);
std::filesystem::path resolvePosePriorPath(const std::filesystem::path& explicit_path);

// Resources: `explicit_path` if given, else the environment variable, else the file in
// resources/ next to the executable's folder, else `fallback`; hmr::InputError(`missing`) if none.
std::filesystem::path resolveResource(const std::filesystem::path& explicit_path,
                                      const char* env_var, const char* file_name,
                                      const std::filesystem::path& fallback, const char* missing);
// The body model ($HMR_MODEL; default the OpenBody model built with the project).
std::filesystem::path resolveModelPath(const std::filesystem::path& explicit_path);
std::filesystem::path defaultAssetsDir();
// The learned engine's weights: `explicit_path`, $HMR_WEIGHTS, resources/lidar_hmr.pt
// (InputError saying how to make them when none exists).
std::filesystem::path resolveWeightsPath(const std::filesystem::path& explicit_path);
// --engine: "auto" (the default of hmr run and hmr demo) is lidar-hmr+fit, the most accurate
// engine (README, Learned engine), when the build has the learned engine and weights are
// found, else smplify-cloud; or an engine's name (InputError for another word).
PersonEngine resolveEngine(const std::string& name, const std::filesystem::path& weights);
// hmr run / hmr demo with a learned engine: hmr-net (the executable that links libtorch)
// registers how to load the network; `hmr` hands such commands to hmr-net (main.cpp).
// loadNetwork gives an empty BodyNetwork for smplify-cloud, and an InputError where no loader
// is registered.
using NetworkLoader =
    std::function<BodyNetwork(const std::filesystem::path& model, const std::filesystem::path& weights)>;
void setNetworkLoader(NetworkLoader loader);
BodyNetwork loadNetwork(PersonEngine engine, const std::filesystem::path& model,
                        const std::filesystem::path& weights);
// A person crop through the reader registry: any format it reads, told by the content (a PLY
// named .dat is still a PLY), in the file's coordinates (the frame's origin added back).
std::vector<Eigen::Vector3f> readCropPoints(const std::filesystem::path& path);

// Runs the scene pipeline over `input` with a progress bar and prints the summary (hmr run and
// the demo).
BatchSummary runScene(const std::filesystem::path& input, const std::filesystem::path& out,
                      const std::filesystem::path& model_path,
                      const std::filesystem::path& prior_path, const BatchOptions& options,
                      bool quiet, int threads = 2, const FrameCallback& on_frame = {},
                      const std::filesystem::path& weights = {},
                      const std::filesystem::path& verifier = {});

// The motion clips in `explicit_dir`, else in the default asset folder's motions/; with no
// explicit folder and no default one, an empty library (procedural poses), said once.
MotionLibrary loadMotionsOrProcedural(const std::filesystem::path& explicit_dir,
                                      const BodyModel& model, bool quiet);

// The person verifier: `explicit_path`, else $HMR_VERIFIER, else resources/person_verifier.json;
// none for the path "none".
std::optional<PersonVerifier> loadVerifier(const std::filesystem::path& explicit_path);

// Throws hmr::InputError for the problem an options struct's Check() found (hmr/core/error.h),
// naming the flag that sets the field: `flags` maps fields, as Check() names them
// ("person.min_distance_m"), to flags ("--distance").
inline void requireValidOptions(const std::string& problem,
                                const std::map<std::string, std::string>& flags) {
  if (problem.empty()) return;
  std::string field = problem.substr(0, problem.find(' '));
  field = field.substr(0, field.find('['));  // "seeds[2]": "seeds"
  const auto it = flags.find(field);
  throw InputError(it == flags.end() ? problem : it->second + ": " + problem);
}

}  // namespace hmr::cli

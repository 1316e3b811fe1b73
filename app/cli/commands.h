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
#include "resources.h"

namespace hmr {
class MotionLibrary;  // hmr/sim/pose_sampler.h
}

namespace hmr::cli {

// Resources, engines and crops (app/common/resources.h), as every program finds them.
using app::defaultAssetsDir;
using app::loadNetwork;
using app::loadVerifier;
using app::readCropPoints;
using app::registerNetworkLoader;
using app::resolveEngine;
using app::resolveModelPath;
using app::resolvePosePriorPath;
using app::resolveResource;
using app::resolveWeightsPath;
using app::setNetworkLoader;

void addBodyCommand(CLI::App& app);
void addBuildModelCommand(CLI::App& app);
void addDemoCommand(CLI::App& app);
void addSynthCommand(CLI::App& app);
// hmr train-verifier, hmr eval-verifier (in hmr-net when built with the learned engine)
void addVerifierCommands(CLI::App& app);
void addFitCommand(CLI::App& app);  // fit and train-pose-prior
void addRunCommand(CLI::App& app);
void addMergeCommand(CLI::App& app);         // hmr merge (in run_command.cpp)
void addExportTracksCommand(CLI::App& app);  // hmr export-tracks (in run_command.cpp)
// --engine and --weights, one meaning for every command that runs the engine (hmr run, demo,
// render, annotate-sim); `when` prefixes the help ("Without --results: ").
void addEngineOptions(CLI::App* cmd, std::string& engine, std::filesystem::path& weights,
                      const std::string& when = "");
void addPathsCommand(CLI::App& app);
void addTrainCommand(CLI::App& app);     // hmr train (the learned engine)
void addNetCommands(CLI::App& app);      // hmr infer, hmr eval (the learned engine)
void addAnnotateCommand(CLI::App& app);  // hmr annotate-sim (the simulated annotator; in hmr-net)
void addRenderCommand(CLI::App& app);    // when built with the scene layer (HMR_HAVE_RENDER)
// Parses and runs `app`; errors print as "hmr: error: ..." (exit 1; 2 for unexpected ones).
int runCommandLine(CLI::App& app, int argc, char** argv);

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

#pragma once
// The `hmr` subcommands. Each registers its options on the CLI11 app and runs as a callback;
// failures throw hmr::Error, which main() reports.
#include <CLI/CLI.hpp>
#include <filesystem>

namespace hmr::cli {

void addBodyCommand(CLI::App& app);
void addBuildModelCommand(CLI::App& app);
void addDemoCommand(CLI::App& app);
void addSynthCommand(CLI::App& app);
void addFitCommand(CLI::App& app);  // fit and train-pose-prior
std::filesystem::path resolvePosePriorPath(const std::filesystem::path& explicit_path);

// The body model to use: `explicit_path` if given, else $HMR_MODEL, else the OpenBody model
// built with the project (next to the executable or in the build tree).
std::filesystem::path resolveModelPath(const std::filesystem::path& explicit_path);
std::filesystem::path defaultAssetsDir();

}  // namespace hmr::cli

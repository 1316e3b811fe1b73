#pragma once
// What every program of the project (hmr, hmr-net, hmr-studio) finds the same way: the body
// model, the pose prior, the weights, the verifier and the assets (flag, environment variable,
// the resources/ folder beside the executable's, the build's default), the engine by name, the
// learned engine's loader, and person crops through the reader registry. No CLI11, no Qt.
#include <Eigen/Core>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "hmr/scene/pipeline.h"
#include "hmr/scene/verify.h"

namespace hmr::app {

// Resources: `explicit_path` if given, else the environment variable, else the installed file
// (PREFIX/share/lidar-hmr-studio/ for PREFIX/bin/<program>), else the file in resources/ next to
// the executable's folder, else `fallback` (the source tree's); hmr::InputError(`missing`) if none.
std::filesystem::path resolveResource(const std::filesystem::path& explicit_path,
                                      const char* env_var, const char* file_name,
                                      const std::filesystem::path& fallback, const char* missing);
// The body model ($HMR_MODEL; default the OpenBody model built with the project).
std::filesystem::path resolveModelPath(const std::filesystem::path& explicit_path);
// The pose prior ($HMR_POSE_PRIOR; default resources/pose_prior.npz).
std::filesystem::path resolvePosePriorPath(const std::filesystem::path& explicit_path);
// The learned engine's weights: `explicit_path`, $HMR_WEIGHTS, resources/lidar_hmr.pt
// (InputError saying how to make them when none exists).
std::filesystem::path resolveWeightsPath(const std::filesystem::path& explicit_path);
// The MakeHuman assets ($HMR_MAKEHUMAN_DIR; default the build's).
std::filesystem::path defaultAssetsDir();
// The person verifier: `explicit_path`, else $HMR_VERIFIER, else resources/person_verifier.json;
// none for the path "none".
std::optional<PersonVerifier> loadVerifier(const std::filesystem::path& explicit_path);
std::filesystem::path resolveVerifierPath(const std::filesystem::path& explicit_path);
// --engine: "auto" is lidar-hmr when the build has the learned engine and weights are found,
// else smplify-cloud; or an engine's name (InputError for another word).
PersonEngine resolveEngine(const std::string& name, const std::filesystem::path& weights);
// The learned engine is loaded by whoever links libtorch (hmr-net, the studio): it registers the
// loader (registerNetworkLoader, in the network library). loadNetwork gives an empty
// BodyNetwork for smplify-cloud, and an InputError where no loader is registered.
using NetworkLoader = std::function<BodyNetwork(const std::filesystem::path& model,
                                                const std::filesystem::path& weights)>;
void setNetworkLoader(NetworkLoader loader);
BodyNetwork loadNetwork(PersonEngine engine, const std::filesystem::path& model,
                        const std::filesystem::path& weights);
void registerNetworkLoader();  // hmr_network_body (network_loader.cpp)
// A person crop through the reader registry: any format it reads, told by the content (a PLY
// named .dat is still a PLY), in the file's coordinates (the frame's origin added back).
std::vector<Eigen::Vector3f> readCropPoints(const std::filesystem::path& path);

}  // namespace hmr::app

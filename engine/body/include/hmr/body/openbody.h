#pragma once
// OpenBody: the project's default body model, derived from the CC0 MakeHuman hm08 assets in
// SMPL's layout, so that nothing restricted is needed to run anything.
//
// Build steps (all deterministic):
//  1. the hm08 `body` group (13,380 vertices, closed genus-0 quads) is triangulated along the
//     shorter quad diagonal and reduced by mirror-symmetric half-edge collapse to about 6,890
//     vertices, a subset of the originals, so weights and shape targets carry over exactly;
//  2. the 24 joints are the heads of the `game_engine` rig bones with SMPL's tree (joint cubes);
//     finger bones merge into the hand joint (thumbs into the wrist) and `Root` into the pelvis;
//  3. the A-pose is re-posed to SMPL's T-pose (arms along +-x, straight elbows and wrists) by
//     linear blend skinning; the frame is SMPL's native one (metres, x left, y up, z forward);
//  4. shapes: `shape_samples` adults are drawn over MakeHuman's macro settings (gender, age,
//     muscle, weight, height, proportions, race), mirror-augmented, re-posed, and reduced by PCA
//     to 10 components scaled by their standard deviation, so betas ~ N(0, I) cover them;
//  5. the joint regressor: for each joint a sparse convex combination (non-negative weights
//     summing to 1) of nearby body vertices, fitted to the joint-cube centres over all samples,
//     mirrored left to right;
//  6. the vertex hierarchy (10 levels) and the mirror map are stored with the model.
#include <filesystem>
#include <nlohmann/json_fwd.hpp>
#include <string>

#include "hmr/body/body_model.h"
#include "hmr/core/progress.h"

namespace hmr {

struct OpenBodyOptions {
  std::filesystem::path assets_dir;  // the MakeHuman asset folder (shared/makehuman)
  int target_vertices = 6890;
  int shape_samples = 400;
  unsigned seed = 20240601;
  std::string Check() const;  // "" when valid, else what is wrong (hmr/core/error.h)
  bool operator==(const OpenBodyOptions&) const = default;
};
// As JSON, every field by its name; reading starts from the defaults, takes the keys present and
// checks the result (hmr::InputError naming `what` and the key; unknown keys are refused).
nlohmann::json toJson(const OpenBodyOptions& options);
OpenBodyOptions openBodyOptionsFromJson(const nlohmann::json& json, const std::string& what);

struct OpenBodyReport {
  int input_vertices = 0;
  int vertices = 0;
  int faces = 0;
  double min_triangle_quality = 0;
  double mean_triangle_quality = 0;
  double regressor_rms_mm = 0;  // joint-regressor fit error over the samples
  double regressor_max_mm = 0;
  std::array<double, kNumJoints> regressor_joint_rms_mm{};
  double mean_height_m = 0;         // standing height of the mean body
  double sample_height_mean_m = 0;  // standing height over the sampled population
  double sample_height_std_m = 0;
  double shape_variance_kept = 0;  // fraction of the population variance the 10 betas explain
  double seconds = 0;
};

// Throws hmr::InputError when the assets are missing or malformed (one message naming the
// folder or file).
BodyModelData buildOpenBody(const OpenBodyOptions& options, OpenBodyReport* report = nullptr,
                            const ProgressCallback& progress = {});

// Standing height (extent along y, metres) of a mesh in the model frame.
double standingHeight(const Points3& vertices);

}  // namespace hmr

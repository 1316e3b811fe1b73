#pragma once
// Smplify-Cloud: fits the body model (betas, pose, translation) to 3D keypoints and a person's
// LiDAR points (LiDAR-HMR's pseudo-label method, which its authors never released).
//
// Cost (all terms least squares; robust where noted), solved by Ceres' Levenberg-Marquardt with
// analytic Jacobians (hmr/solve/lbs_jacobian.h; finite-difference checked in the tests):
//   keypoints   sum_j (w_j / s_k)^2 |P_j - k_j|^2              any subset, per-joint weights;
//                                                              user-corrected ones get large w
//   points      sum_i rho(|p_i - q_i|^2 / s_p^2)               q_i the closest point on the mesh
//                                                              (one-sided: points to surface),
//                                                              rho = Cauchy; closest points are
//                                                              found again between rounds
//   pose prior  l_pose^2 |L_k^T (theta - mu_k)|^2               GMM component k chosen per round
//   shape prior l_shape^2 |b|^2                                betas ~ N(0, I)
//   limits      l_limit^2 sum (hinge outside the joint limits)^2
// Initialisation: the rest skeleton aligned to the torso keypoints (Kabsch), or `init`
// (the studio's edit-then-refit). Non-convergence is reported in the summary, not thrown.
// Cancelling (control's token or progress callback, checked every Ceres iteration) ends the
// fit with Termination::kCancelled and the parameters reached so far.
// Frames: keypoints and points in one frame (e.g. the sensor's); the result is in that frame.
#include <array>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

#include "hmr/body/body_model.h"
#include "hmr/body/keypoints.h"
#include "hmr/core/control.h"
#include "hmr/solve/pose_prior.h"

namespace hmr {

template <class T>
class JsonFields;  // hmr/io/json_file.h

struct FitOptions {
  double keypoint_sigma_m = 0.02;
  double point_sigma_m = 0.02;
  double point_robust_m = 0.05;  // Cauchy scale
  double pose_prior_weight = 0.7;
  double shape_weight = 2.0;
  double limit_weight = 30.0;
  int max_points = 500;  // points are subsampled evenly beyond this
  int rounds = 4;        // closest-point updates
  int iterations_per_round = 30;
  std::string Check() const;  // "" when valid, else what is wrong (hmr/core/error.h)
  bool operator==(const FitOptions&) const = default;
};
// As JSON, every field by its name; reading starts from the defaults, takes the keys present and
// checks the result (hmr::InputError naming `what` and the key; unknown keys are refused).
nlohmann::json toJson(const FitOptions& options);
FitOptions fitOptionsFromJson(const nlohmann::json& json, const std::string& what);
const JsonFields<FitOptions>& fitOptionsFields();  // for structs holding FitOptions

struct FitSummary {
  Termination termination = Termination::kFailure;
  bool converged() const { return termination == Termination::kConverged; }
  std::string message;
  int iterations = 0;
  double initial_cost = 0;
  double final_cost = 0;
  int points_used = 0;
  int keypoints_used = 0;
  double seconds = 0;
};

struct FitResult {
  BodyParams params;
  BodyOutput body;
  FitSummary summary;
};

// Stay-close terms around a reference body (the correction refit, hmr/solve/refit.h):
//   pose   sum_k (pose_weight_k)^2 |theta_k - theta_ref_k|^2   local axis-angle (root: global)
//   shape  shape_weight^2 |b - b_ref|^2
struct FitAnchor {
  BodyParams reference;
  std::array<double, kNumJoints> pose_weight{};  // 1 / sigma (radians); 0: no term
  double shape_weight = 0;                       // 1 / sigma; 0: no term
};

// Throws hmr::InputError when there is nothing to fit (no keypoints and no points) or an
// input holds non-finite values. `anchor` (optional) adds its stay-close terms.
FitResult fitBody(const BodyModel& model, const PosePrior* prior, const KeypointSet& keypoints,
                  const std::vector<Eigen::Vector3f>& points, const FitOptions& options = {},
                  const BodyParams* init = nullptr, const Control& control = {},
                  const FitAnchor* anchor = nullptr);
// A cold start from the points when the keypoints cannot place the body (fewer than 5): the
// body starts upright (z up) in the prior's most common pose, facing the sensor (the origin)
// and turned by `heading_starts` equally spaced headings; the lowest cost wins (a points-only
// fit cannot tell front from back by itself). With 5 or more keypoints: one fitBody. This is
// what `hmr run` and `hmr fit --points` do.
FitResult fitFromColdStart(const BodyModel& model, const PosePrior* prior,
                           const KeypointSet& keypoints, const std::vector<Eigen::Vector3f>& points,
                           const FitOptions& options, int heading_starts,
                           const Control& control = {});

// The summary as JSON: {"termination", "converged", "message", "iterations", "initial_cost",
// "final_cost", "points_used", "keypoints_used", "seconds"}; fitSummaryFromJson reads it back
// (missing keys keep their defaults; an unknown termination is an InputError naming `what`).
nlohmann::json fitSummaryToJson(const FitSummary& summary);
FitSummary fitSummaryFromJson(const nlohmann::json& json, const std::string& what);

// The fit's residual terms at `params`, with their Jacobians with respect to the solver's
// tangent parameters (LbsLinearization's), for derivative checks and diagnostics.
struct FitTerms {
  std::vector<std::string> names;
  std::vector<Eigen::VectorXd> residuals;
  std::vector<Eigen::MatrixXd> jacobians;
};
// Closest points are taken on the mesh of `correspondences_at` (default: `params`), so that a
// derivative check can hold them fixed.
FitTerms evaluateFitTerms(const BodyModel& model, const PosePrior* prior,
                          const KeypointSet& keypoints, const std::vector<Eigen::Vector3f>& points,
                          const FitOptions& options, const BodyParams& params,
                          const BodyParams* correspondences_at = nullptr,
                          const FitAnchor* anchor = nullptr);

}  // namespace hmr

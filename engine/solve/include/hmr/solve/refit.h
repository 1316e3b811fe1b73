#pragma once
// The correction refit: the body after the user has moved some of its joints. One function for
// the studio's drag refits, its final refit, Edit > Refit and `hmr fit --init`.
//
// The body the engine proposed (the reference) is a prior on everything the user did not
// touch; the corrected joints are hard constraints. With C the corrected joints:
//   corrected   |P_k - u_k| / user_sigma_m              k in C (the user's positions)
//   joints      |P_k - R_k| / joint_sigma_m             every joint whose position no
//                                                       correction implies must move (R the
//                                                       reference's joints)
//   rotations   |theta_k - theta_ref_k| / pose_sigma    local axis-angle of each joint (the
//                                                       root's global); chain_pose_sigma for
//                                                       the chain_depth ancestors of each
//                                                       corrected joint (they may turn)
//   shape       |b - b_ref| / shape_sigma
//   points, joint limits, pose prior: Smplify-Cloud's terms (hmr/solve/fit.h), `fit`'s weights.
// "Must move": a corrected joint, its descendants, and the joints below a turning ancestor.
// A corrected pelvis moves the whole body (translation), its pose kept by the rotation terms.
//
// Front/back: with corrections, the final refit also starts from the reference turned 180
// degrees about the vertical (and turned and mirrored left to right), each with its own
// stay-close terms; a turned hypothesis wins only when its cost is lower by flip_margin (a
// fraction of the reference hypothesis' cost), so a body is turned only on the user's
// evidence. Without corrections nothing is turned.
//
// kFinal starts from the reference (so the result depends only on the reference, the
// corrections and the points: the studio and the command line agree); kDrag starts from
// `start` (the body shown, for continuity) with fewer points and iterations.
#include <array>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

#include "hmr/body/body_model.h"
#include "hmr/core/control.h"
#include "hmr/solve/fit.h"
#include "hmr/solve/pose_prior.h"

namespace hmr {

struct RefitOptions {
  double user_sigma_m = 0.005;
  double joint_sigma_m = 0.02;
  double pose_sigma_rad = 0.15;
  double chain_pose_sigma_rad = 1.5;
  int chain_depth = 3;
  double shape_sigma = 0.3;
  bool flip_hypotheses = true;
  double flip_margin = 0.1;
  double flip_min_move_m = 0.15;  // turned hypotheses only for a correction this far
  // Points, limits and the pose prior (its keypoint_sigma_m scales the joint terms' weights).
  FitOptions fit = defaultFit();
  int drag_rounds = 1;
  int drag_iterations = 10;
  int drag_max_points = 200;
  std::string Check() const;  // "" when valid, else what is wrong
  bool operator==(const RefitOptions&) const = default;
  static FitOptions defaultFit();
};
nlohmann::json toJson(const RefitOptions& options);
RefitOptions refitOptionsFromJson(const nlohmann::json& json, const std::string& what);

enum class RefitMode { kDrag, kFinal };

struct Corrections {
  JointPositions positions = JointPositions::Zero();
  std::array<bool, kNumJoints> set{};
  int count() const;
};

struct RefitResult {
  BodyParams params;
  BodyOutput body;
  FitSummary summary;
  int hypothesis = 0;  // 0: as proposed, 1: turned, 2: turned and mirrored
};

// Throws hmr::InputError on non-finite inputs.
RefitResult refitBody(const BodyModel& model, const PosePrior* prior, const BodyParams& reference,
                      const Corrections& corrections, const std::vector<Eigen::Vector3f>& points,
                      const RefitOptions& options, RefitMode mode,
                      const BodyParams* start = nullptr, const Control& control = {});

// The reference turned by 180 degrees about the vertical (z) through its root joint; with
// `mirror` also mirrored left to right first (the same silhouette seen from the other side).
BodyParams turnedAboutVertical(const BodyModel& model, const BodyParams& params, bool mirror);

// The joints whose position a correction of `corrected` implies must move, and the joints that
// may turn (chain_depth ancestors of each corrected joint).
struct CorrectionReach {
  std::array<bool, kNumJoints> moves{};
  std::array<bool, kNumJoints> turns{};
};
CorrectionReach correctionReach(const std::array<bool, kNumJoints>& corrected, int chain_depth);

}  // namespace hmr

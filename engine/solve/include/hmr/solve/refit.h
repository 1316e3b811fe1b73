#pragma once
// The correction refit: the body after the user has moved some of its joints. One function for
// the studio's drag refits, its final refit, Edit > Refit and `hmr fit --init`.
//
// The body the engine proposed (the reference) is a prior on everything the user did not
// touch; the corrected joints are hard constraints. With C the corrected joints:
//   corrected   |P_k - u_k| / user_sigma_m              k in C (the user's positions)
//   joints      |P_k - R_k| / joint_sigma_m             every joint whose position no
//                                                       correction implies must move (R the
//                                                       reference's joints); follow_sigma_m
//                                                       for the corrected joints' descendants
//                                                       (they stay if the bones allow)
//   rotations   |theta_k - theta_ref_k| / pose_sigma    local axis-angle of each joint (the
//                                                       root's global); chain_pose_sigma for
//                                                       a corrected joint and its chain_depth
//                                                       ancestors (they may turn)
//   shape       |b - b_ref| / shape_sigma
//   points, pose prior: Smplify-Cloud's terms (hmr/solve/fit.h), `fit`'s weights; only the
//   points within point_gate_m of the reference body (not a neighbour's or an occluder's); no
//   joint limits by default (the engine's bodies often lie outside them).
// "Must move": a corrected joint and the ancestors between it and the top of its chain (the
// top itself stays). A corrected pelvis moves the whole body, its pose kept by the rotations.
//
// Front/back and left/right: when at least flip_min_corrections corrections lie flip_min_move_m
// or more from the reference's joints, the final refit also tries the reference turned 180
// degrees about the vertical, reflected through its frontal plane (turned and mirrored: front
// and back swap, the limbs keep their sides in space) and mirrored left to right in place (the
// limbs swap sides), each with its own stay-close terms. Each is screened by a short solve; the
// best is solved fully and wins only when its cost is lower than the reference hypothesis' by
// flip_margin (a fraction of it), so a body is turned only on the user's evidence. Likewise,
// from one such correction, the legs swapped (each takes the other's mirrored pose: which leg
// is in front, the commonest confusion seen from the side) and the arms swapped.
//
// Without corrections the result is the reference itself: a refit with no user change never
// changes the body (fitting the engine's body to the points made 3 of 30 held-out persons
// worse by more than 1 cm; README, the studio).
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
  double chain_pose_sigma_rad = 0.5;
  int chain_depth = 2;
  double follow_sigma_m = 0.05;
  // > 0: only the points within this distance of the reference body's vertices take part.
  double point_gate_m = 0.10;
  double shape_sigma = 0.3;
  bool flip_hypotheses = true;
  double flip_margin = 0.3;
  double flip_min_move_m = 0.15;   // turned hypotheses only with corrections this far ...
  int flip_min_corrections = 2;    // ... at least this many of them
  int flip_screen_iterations = 6;  // each hypothesis is screened by a short solve first
  // Points, limits and the pose prior (its keypoint_sigma_m scales the joint terms' weights).
  FitOptions fit = defaultFit();
  int drag_rounds = 1;
  int drag_iterations = 6;
  int drag_max_points = 150;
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

// A refit that chose another hypothesis says so in its summary's message: this prefix and the
// hypothesis ("hypothesis: legs swapped").
inline constexpr const char* kHypothesisPrefix = "hypothesis: ";

struct RefitResult {
  BodyParams params;
  BodyOutput body;
  FitSummary summary;
  // 0: as proposed, 1: turned, 2: turned and mirrored, 3: mirrored, 4: legs swapped, 5: arms
  int hypothesis = 0;
};

// Throws hmr::InputError on non-finite inputs.
RefitResult refitBody(const BodyModel& model, const PosePrior* prior, const BodyParams& reference,
                      const Corrections& corrections, const std::vector<Eigen::Vector3f>& points,
                      const RefitOptions& options, RefitMode mode,
                      const BodyParams* start = nullptr, const Control& control = {});

// The body turned by 180 degrees about the vertical (z) through its root joint; with `mirror`
// also mirrored left to right first (the same silhouette seen from the other side).
BodyParams turnedAboutVertical(const BodyModel& model, const BodyParams& params, bool mirror);
// The body mirrored left to right about its own sagittal plane, in place (its limbs swap sides).
BodyParams mirroredInPlace(const BodyModel& model, const BodyParams& params);
// The legs (hips down) or the arms (collars down) swapped: each takes the other's mirrored
// local rotations.
BodyParams swappedLimbs(const BodyParams& params, bool legs);

// What a correction of `corrected` reaches: the joints whose position it implies must move,
// the joints that may turn (each corrected joint and its chain_depth ancestors, never the
// root), and the descendants of corrected joints (held where they were, softly).
struct CorrectionReach {
  std::array<bool, kNumJoints> moves{};
  std::array<bool, kNumJoints> turns{};
  std::array<bool, kNumJoints> follows{};
};
CorrectionReach correctionReach(const std::array<bool, kNumJoints>& corrected, int chain_depth);

}  // namespace hmr

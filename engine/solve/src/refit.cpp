#include "hmr/solve/refit.h"

#include <fmt/format.h>

#include <Eigen/Geometry>
#include <chrono>
#include <cmath>
#include <nlohmann/json.hpp>
#include <numbers>

#include "hmr/body/rotation.h"
#include "hmr/core/error.h"
#include "hmr/io/json_file.h"
#include "hmr/solve/near_points.h"

namespace hmr {
namespace {

const JsonFields<RefitOptions>& refitOptionsFields() {
  static const JsonFields<RefitOptions> fields =
      JsonFields<RefitOptions>()
          .add("user_sigma_m", &RefitOptions::user_sigma_m)
          .add("joint_sigma_m", &RefitOptions::joint_sigma_m)
          .add("pose_sigma_rad", &RefitOptions::pose_sigma_rad)
          .add("chain_pose_sigma_rad", &RefitOptions::chain_pose_sigma_rad)
          .add("chain_depth", &RefitOptions::chain_depth)
          .add("follow_sigma_m", &RefitOptions::follow_sigma_m)
          .add("point_gate_m", &RefitOptions::point_gate_m)
          .add("shape_sigma", &RefitOptions::shape_sigma)
          .add("flip_hypotheses", &RefitOptions::flip_hypotheses)
          .add("flip_margin", &RefitOptions::flip_margin)
          .add("flip_min_move_m", &RefitOptions::flip_min_move_m)
          .add("flip_min_corrections", &RefitOptions::flip_min_corrections)
          .add("flip_screen_iterations", &RefitOptions::flip_screen_iterations)
          .addObject("fit", &RefitOptions::fit, fitOptionsFields())
          .add("drag_rounds", &RefitOptions::drag_rounds)
          .add("drag_iterations", &RefitOptions::drag_iterations)
          .add("drag_max_points", &RefitOptions::drag_max_points);
  return fields;
}

// `params` rotated by `q` about the world point `centre`.
BodyParams rotatedAbout(const BodyModel& model, const BodyParams& params, const Eigen::Matrix3d& q,
                        const Eigen::Vector3d& centre) {
  const Eigen::Vector3d j0 = model.restJoints(params.betas).row(0).transpose();
  const Eigen::Vector3d root = j0 + params.transl;
  BodyParams out = params;
  out.pose.row(0) =
      matrixToAxisAngle(q * axisAngleToMatrix(params.pose.row(0).transpose())).transpose();
  out.transl = q * (root - centre) + centre - j0;
  return out;
}

}  // namespace

FitOptions RefitOptions::defaultFit() {
  FitOptions f;
  f.point_sigma_m = 0.03;
  f.point_robust_m = 0.05;
  f.pose_prior_weight = 0.2;
  f.shape_weight = 0;  // the stay-close shape term replaces the N(0, I) prior
  // No joint-limit term: the engine's bodies often sit outside the limits (made for cold fits),
  // and pulling them in moved whole bodies by 20 cm for a 5 cm knee correction; without it,
  // no correction of the simulated annotator made the untouched joints worse on average.
  f.limit_weight = 0;
  f.max_points = 200;
  f.rounds = 2;
  f.iterations_per_round = 15;
  return f;
}

std::string RefitOptions::Check() const {
  return OptionCheck()
      .nested("fit", fit.Check())
      .require(user_sigma_m > 0, "user_sigma_m", "be > 0", user_sigma_m)
      .require(joint_sigma_m > 0, "joint_sigma_m", "be > 0", joint_sigma_m)
      .require(pose_sigma_rad > 0, "pose_sigma_rad", "be > 0", pose_sigma_rad)
      .require(chain_pose_sigma_rad > 0, "chain_pose_sigma_rad", "be > 0", chain_pose_sigma_rad)
      .require(chain_depth >= 0 && chain_depth <= 8, "chain_depth", "lie in [0, 8]", chain_depth)
      .require(shape_sigma > 0, "shape_sigma", "be > 0", shape_sigma)
      .require(follow_sigma_m > 0, "follow_sigma_m", "be > 0", follow_sigma_m)
      .require(point_gate_m >= 0, "point_gate_m", "be >= 0", point_gate_m)
      .require(flip_margin >= 0 && flip_margin < 1, "flip_margin", "lie in [0, 1)", flip_margin)
      .require(flip_min_move_m >= 0, "flip_min_move_m", "be >= 0", flip_min_move_m)
      .require(flip_min_corrections >= 1, "flip_min_corrections", "be >= 1", flip_min_corrections)
      .require(flip_screen_iterations >= 1, "flip_screen_iterations", "be >= 1",
               flip_screen_iterations)
      .require(drag_rounds >= 1, "drag_rounds", "be >= 1", drag_rounds)
      .require(drag_iterations >= 1, "drag_iterations", "be >= 1", drag_iterations)
      .require(drag_max_points >= 0, "drag_max_points", "be >= 0", drag_max_points)
      .problem();
}

nlohmann::json toJson(const RefitOptions& options) {
  nlohmann::json j;
  refitOptionsFields().write(options, j);
  return j;
}

RefitOptions refitOptionsFromJson(const nlohmann::json& json, const std::string& what) {
  return readOptionsJson(refitOptionsFields(), json, what);
}

int Corrections::count() const {
  int n = 0;
  for (const bool s : set) n += s ? 1 : 0;
  return n;
}

CorrectionReach correctionReach(const std::array<bool, kNumJoints>& corrected, int chain_depth) {
  CorrectionReach reach;
  if (corrected[0]) {  // the pelvis: the whole body moves with it, its pose kept
    reach.moves.fill(true);
    return reach;
  }
  for (int k = 0; k < kNumJoints; ++k) {
    if (!corrected[static_cast<std::size_t>(k)]) continue;
    reach.moves[static_cast<std::size_t>(k)] = true;
    reach.turns[static_cast<std::size_t>(k)] = true;  // to keep its subtree where it was
    int a = kSmplParents[static_cast<std::size_t>(k)];
    // The root never turns for a correction: its orientation holds the rest of the body.
    for (int d = 0; d < chain_depth && a > 0; ++d, a = kSmplParents[static_cast<std::size_t>(a)]) {
      reach.turns[static_cast<std::size_t>(a)] = true;
      if (d + 1 < chain_depth) reach.moves[static_cast<std::size_t>(a)] = true;  // not the top
    }
  }
  for (int j = 1; j < kNumJoints; ++j) {  // parents come before their children
    const auto uj = static_cast<std::size_t>(j);
    const auto p = static_cast<std::size_t>(kSmplParents[uj]);
    reach.follows[uj] = !corrected[uj] && (corrected[p] || reach.follows[p]);
  }
  return reach;
}

BodyParams turnedAboutVertical(const BodyModel& model, const BodyParams& params, bool mirror) {
  const Eigen::Vector3d root = model.restJoints(params.betas).row(0).transpose() + params.transl;
  const Eigen::Matrix3d half_turn =
      Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return rotatedAbout(model, mirror ? mirroredInPlace(model, params) : params, half_turn, root);
}

BodyParams mirroredInPlace(const BodyModel& model, const BodyParams& params) {
  // mirrorParams reflects world x; the body is first turned to face along world y (its
  // sagittal plane then is x = root.x), mirrored, put back on its root and turned back.
  const Eigen::Vector3d root = model.restJoints(params.betas).row(0).transpose() + params.transl;
  const Eigen::Vector3d facing =
      axisAngleToMatrix(params.pose.row(0).transpose()) * Eigen::Vector3d::UnitZ();
  const double heading = std::atan2(facing.y(), facing.x());
  const Eigen::Matrix3d to_y =
      Eigen::AngleAxisd(std::numbers::pi / 2 - heading, Eigen::Vector3d::UnitZ())
          .toRotationMatrix();
  BodyParams m = mirrorParams(rotatedAbout(model, params, to_y, root));
  m.transl = root - model.restJoints(m.betas).row(0).transpose();
  return rotatedAbout(model, m, to_y.transpose(), root);
}

BodyParams swappedLimbs(const BodyParams& params, bool legs) {
  static constexpr std::array<int, 4> kLeftLeg = {1, 4, 7, 10};
  static constexpr std::array<int, 5> kLeftArm = {13, 16, 18, 20, 22};
  BodyParams out = params;
  auto swap = [&](int left) {
    const int right = kMirrorJoint[static_cast<std::size_t>(left)];
    for (const auto& [to, from] : {std::pair{left, right}, std::pair{right, left}}) {
      const Eigen::RowVector3d a = params.pose.row(from);
      out.pose.row(to) << a.x(), -a.y(), -a.z();
    }
  };
  if (legs) {
    for (const int k : kLeftLeg) swap(k);
  } else {
    for (const int k : kLeftArm) swap(k);
  }
  return out;
}

RefitResult refitBody(const BodyModel& model, const PosePrior* prior, const BodyParams& reference,
                      const Corrections& corrections, const std::vector<Eigen::Vector3f>& points,
                      const RefitOptions& options, RefitMode mode, const BodyParams* start,
                      const Control& control) {
  requireValid(options.Check(), "refit options");
  const auto clock = std::chrono::steady_clock::now();
  if (!reference.pose.allFinite() || !reference.betas.allFinite() || !reference.transl.allFinite())
    throw InputError("refit: the reference body holds non-finite values");
  for (int k = 0; k < kNumJoints; ++k) {
    if (corrections.set[static_cast<std::size_t>(k)] && !corrections.positions.row(k).allFinite())
      throw InputError(fmt::format("refit: the corrected {} is not finite",
                                   kSmplJointNames[static_cast<std::size_t>(k)]));
  }
  RefitResult out;
  const BodyOutput reference_body = model.forward(reference);
  if (corrections.count() == 0) {  // nothing to correct: the engine's body, untouched
    out.params = reference;
    out.body = reference_body;
    out.summary.termination = Termination::kConverged;
    out.summary.message = "no corrections: the reference body";
    out.summary.seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - clock).count();
    return out;
  }
  const CorrectionReach reach = correctionReach(corrections.set, options.chain_depth);
  // Only the points the engine's body explains take part: a neighbour's or an occluder's points
  // in the crop must not pull the body away (seen on street scenes: 20 cm for a 5 cm knee).
  std::vector<Eigen::Vector3f> gated;
  if (options.point_gate_m > 0) {
    const std::vector<char> near =
        nearVertices(points, reference_body.vertices, options.point_gate_m);
    for (std::size_t i = 0; i < points.size(); ++i) {
      if (near[i]) gated.push_back(points[i]);
    }
  } else {
    gated = points;
  }
  FitOptions fit = options.fit;
  if (mode == RefitMode::kDrag) {
    fit.rounds = options.drag_rounds;
    fit.iterations_per_round = options.drag_iterations;
    fit.max_points = options.drag_max_points;
  }
  const double user_w = std::pow(fit.keypoint_sigma_m / options.user_sigma_m, 2);
  const double joint_w = std::pow(fit.keypoint_sigma_m / options.joint_sigma_m, 2);
  const double follow_w = std::pow(fit.keypoint_sigma_m / options.follow_sigma_m, 2);

  auto solve = [&](const BodyParams& ref, const BodyParams& from, const FitOptions& o) {
    const JointPositions ref_joints = model.forward(ref).joints;
    KeypointSet kp;
    for (int k = 0; k < kNumJoints; ++k) {
      const auto uk = static_cast<std::size_t>(k);
      if (corrections.set[uk]) {
        kp.positions.row(k) = corrections.positions.row(k);
        kp.weight[uk] = user_w;
      } else if (!reach.moves[uk]) {
        kp.positions.row(k) = ref_joints.row(k);
        kp.weight[uk] = reach.follows[uk] ? follow_w : joint_w;
      }
    }
    FitAnchor anchor;
    anchor.reference = ref;
    for (int k = 0; k < kNumJoints; ++k) {
      const auto uk = static_cast<std::size_t>(k);
      anchor.pose_weight[uk] =
          1.0 / (reach.turns[uk] ? options.chain_pose_sigma_rad : options.pose_sigma_rad);
    }
    anchor.shape_weight = 1.0 / options.shape_sigma;
    if (kp.count() == 0 && gated.empty()) return FitResult{from, model.forward(from), {}};
    return fitBody(model, prior, kp, gated, o, &from, control, &anchor);
  };

  FitResult best =
      solve(reference, start != nullptr && mode == RefitMode::kDrag ? *start : reference, fit);
  // Other hypotheses only on the user's evidence: enough corrections far from the reference.
  int far = 0;
  if (mode == RefitMode::kFinal && options.flip_hypotheses) {
    for (int k = 0; k < kNumJoints; ++k) {
      if (corrections.set[static_cast<std::size_t>(k)] &&
          (corrections.positions.row(k) - reference_body.joints.row(k)).norm() >=
              options.flip_min_move_m)
        ++far;
    }
  }
  if (far >= 1 && best.summary.termination != Termination::kCancelled) {
    const double keep = (1 - options.flip_margin) * best.summary.final_cost;
    FitOptions screen = fit;
    screen.rounds = 1;
    screen.iterations_per_round = options.flip_screen_iterations;
    int pick = 0;
    BodyParams pick_ref;
    FitResult pick_fit;
    for (int h = 1; h <= 5; ++h) {
      if (h <= 3 && far < options.flip_min_corrections) continue;  // whole-body ones need more
      const BodyParams alt = h == 5   ? swappedLimbs(reference, false)
                             : h == 4 ? swappedLimbs(reference, true)
                             : h == 3 ? mirroredInPlace(model, reference)
                                      : turnedAboutVertical(model, reference, h == 2);
      FitResult f = solve(alt, alt, screen);
      if (f.summary.termination == Termination::kCancelled) break;
      if (f.summary.final_cost < keep &&
          (pick == 0 || f.summary.final_cost < pick_fit.summary.final_cost)) {
        pick = h;
        pick_ref = alt;
        pick_fit = std::move(f);
      }
    }
    if (pick != 0) {
      FitResult f = solve(pick_ref, pick_fit.params, fit);
      if (f.summary.termination != Termination::kCancelled && f.summary.final_cost < keep) {
        best = std::move(f);
        out.hypothesis = pick;
      }
    }
  }
  out.params = std::move(best.params);
  out.body = std::move(best.body);
  out.summary = best.summary;
  if (out.hypothesis != 0)
    out.summary.message = std::string(kHypothesisPrefix) +
                          std::array{"",
                                     "turned about the vertical",
                                     "turned and mirrored",
                                     "mirrored left to right",
                                     "legs swapped",
                                     "arms swapped"}[static_cast<std::size_t>(out.hypothesis)];
  out.summary.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - clock).count();
  return out;
}

}  // namespace hmr

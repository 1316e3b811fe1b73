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
          .add("shape_sigma", &RefitOptions::shape_sigma)
          .add("flip_hypotheses", &RefitOptions::flip_hypotheses)
          .add("flip_margin", &RefitOptions::flip_margin)
          .add("flip_min_move_m", &RefitOptions::flip_min_move_m)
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
  out.pose.row(0) = matrixToAxisAngle(q * axisAngleToMatrix(params.pose.row(0).transpose())).transpose();
  out.transl = q * (root - centre) + centre - j0;
  return out;
}

struct Hypothesis {
  BodyParams reference;
  JointPositions joints;
};

}  // namespace

FitOptions RefitOptions::defaultFit() {
  FitOptions f;
  f.point_sigma_m = 0.03;
  f.point_robust_m = 0.05;
  f.pose_prior_weight = 0.2;
  f.shape_weight = 0;  // the stay-close shape term replaces the N(0, I) prior
  f.max_points = 300;
  f.rounds = 3;
  f.iterations_per_round = 20;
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
      .require(flip_margin >= 0 && flip_margin < 1, "flip_margin", "lie in [0, 1)", flip_margin)
      .require(flip_min_move_m >= 0, "flip_min_move_m", "be >= 0", flip_min_move_m)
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
  for (int k = 0; k < kNumJoints; ++k) {
    if (!corrected[static_cast<std::size_t>(k)]) continue;
    int a = kSmplParents[static_cast<std::size_t>(k)];
    // The root never turns for a correction: its orientation holds the rest of the body.
    for (int d = 0; d < chain_depth && a > 0; ++d, a = kSmplParents[static_cast<std::size_t>(a)])
      reach.turns[static_cast<std::size_t>(a)] = true;
  }
  for (int j = 0; j < kNumJoints; ++j) {  // parents come before their children
    const auto uj = static_cast<std::size_t>(j);
    const int p = kSmplParents[uj];
    reach.moves[uj] = corrected[uj] ||
                      (p >= 0 && (reach.moves[static_cast<std::size_t>(p)] ||
                                  reach.turns[static_cast<std::size_t>(p)]));
  }
  return reach;
}

BodyParams turnedAboutVertical(const BodyModel& model, const BodyParams& params, bool mirror) {
  const Eigen::Vector3d root =
      model.restJoints(params.betas).row(0).transpose() + params.transl;
  const Eigen::Matrix3d half_turn =
      Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  if (!mirror) return rotatedAbout(model, params, half_turn, root);
  // Mirrored left to right about the body's own sagittal plane, then turned: a reflection
  // through its frontal plane (front and back swap, the limbs keep their sides in space).
  // mirrorParams reflects world x, so the body is first turned to face along world y.
  const Eigen::Vector3d facing = axisAngleToMatrix(params.pose.row(0).transpose()) * Eigen::Vector3d::UnitZ();
  const double heading = std::atan2(facing.y(), facing.x());
  const Eigen::Matrix3d to_y =
      Eigen::AngleAxisd(std::numbers::pi / 2 - heading, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  BodyParams m = mirrorParams(rotatedAbout(model, params, to_y, root));
  m.transl = root - model.restJoints(m.betas).row(0).transpose();
  return rotatedAbout(model, m, half_turn * to_y.transpose(), root);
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
  const CorrectionReach reach = correctionReach(corrections.set, options.chain_depth);
  FitOptions fit = options.fit;
  if (mode == RefitMode::kDrag) {
    fit.rounds = options.drag_rounds;
    fit.iterations_per_round = options.drag_iterations;
    fit.max_points = options.drag_max_points;
  }
  const double user_w = std::pow(fit.keypoint_sigma_m / options.user_sigma_m, 2);
  const double joint_w = std::pow(fit.keypoint_sigma_m / options.joint_sigma_m, 2);

  auto solve = [&](const BodyParams& ref, const BodyParams& from) {
    const JointPositions ref_joints = model.forward(ref).joints;
    KeypointSet kp;
    for (int k = 0; k < kNumJoints; ++k) {
      const auto uk = static_cast<std::size_t>(k);
      if (corrections.set[uk]) {
        kp.positions.row(k) = corrections.positions.row(k);
        kp.weight[uk] = user_w;
      } else if (!reach.moves[uk]) {
        kp.positions.row(k) = ref_joints.row(k);
        kp.weight[uk] = joint_w;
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
    return fitBody(model, prior, kp, points, fit, &from, control, &anchor);
  };

  RefitResult out;
  FitResult best = solve(reference, start != nullptr && mode == RefitMode::kDrag ? *start : reference);
  // Turned hypotheses only on the user's evidence: a correction far from the reference's joint.
  bool far = false;
  if (mode == RefitMode::kFinal && options.flip_hypotheses) {
    const JointPositions ref_joints = model.forward(reference).joints;
    for (int k = 0; k < kNumJoints; ++k) {
      if (corrections.set[static_cast<std::size_t>(k)] &&
          (corrections.positions.row(k) - ref_joints.row(k)).norm() > options.flip_min_move_m)
        far = true;
    }
  }
  if (far) {
    const double keep = best.summary.final_cost;
    for (int h = 1; h <= 2 && best.summary.termination != Termination::kCancelled; ++h) {
      const BodyParams turned = turnedAboutVertical(model, reference, h == 2);
      FitResult f = solve(turned, turned);
      if (f.summary.termination != Termination::kCancelled &&
          f.summary.final_cost < (1 - options.flip_margin) * keep &&
          f.summary.final_cost < best.summary.final_cost) {
        best = std::move(f);
        out.hypothesis = h;
      }
    }
  }
  out.params = std::move(best.params);
  out.body = std::move(best.body);
  out.summary = best.summary;
  out.summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - clock).count();
  return out;
}

}  // namespace hmr

#pragma once
// Body-model parameters in SMPL's layout, and their JSON form with smplx-style keys:
//   "global_orient": 3 (axis-angle of joint 0), "body_pose": 69 (joints 1..23; 63, SMPL-X's
//   body without the hands, is accepted),
//   "betas": up to the model's shape count (missing ones are 0), "transl": 3 (metres).
// Nested arrays ([[...]], as smplx writes batch-1 tensors) are flattened. SMPL-style keys
// "pose" (72, joint 0 first), "trans" and "beta" are read too.
#include <Eigen/Core>
#include <filesystem>
#include <nlohmann/json_fwd.hpp>
#include <string>

namespace hmr {

inline constexpr int kNumJoints = 24;

struct BodyParams {
  // Local joint rotations, axis-angle, radians; row 0 is the global orientation.
  Eigen::Matrix<double, kNumJoints, 3, Eigen::RowMajor> pose =
      Eigen::Matrix<double, kNumJoints, 3, Eigen::RowMajor>::Zero();
  Eigen::VectorXd betas = Eigen::VectorXd::Zero(10);
  Eigen::Vector3d transl = Eigen::Vector3d::Zero();
};

// `what` names the source in error messages (a file name). Throws hmr::InputError on a missing
// or wrongly sized key, or a non-finite value.
BodyParams bodyParamsFromJson(const nlohmann::json& json, const std::string& what);
BodyParams readBodyParams(const std::filesystem::path& path);
nlohmann::json bodyParamsToJson(const BodyParams& params);

}  // namespace hmr

#pragma once
// First-order model of the body's forward pass, for Gauss-Newton solvers (MeshIK's polish and
// the keypoint/point-cloud fit).
//
// Parameters (n = 72 + B + 3): per joint a rotation increment d_k in the world frame, applied
// about the posed joint P_k to the whole subtree of k; then the betas; then the translation.
// For a posed vertex v_i = sum_j w_ij T_j x_i:
//   dv_i / d d_k  = -[u_ik]x,   u_ik = sum_{j in subtree(k)} w_ij (T_j x_i - P_k)
//   dv_i / d b    = sum_j w_ij (R_j (S_i - dJ_j) + dP_j),  dP_j = dP_parent + R_parent (dJ_j -
//   dJ_parent) dv_i / d t    = I
// and for a posed joint P_m: dP_m / d d_k = -[P_m - P_k]x for proper ancestors k of m.
// Pose blend shapes are not differentiated (OpenBody has none).
#include <Eigen/Core>
#include <vector>

#include "hmr/body/body_model.h"

namespace hmr {

class LbsLinearization {
 public:
  explicit LbsLinearization(const BodyModel& model);
  int numParams() const { return 72 + nb_ + 3; }
  // Forward kinematics at `params` (rest shape, transforms, joint positions and their shape
  // derivatives).
  void setState(const BodyParams& params);
  // Posed vertex i; `jac` (3 x numParams) receives its Jacobian. `active` (optional) receives
  // the joints whose rotation columns are non-zero (the betas and translation always are).
  // `rotations` false leaves the rotation columns zero (for solves over betas and translation).
  Eigen::Vector3d vertex(int i, Eigen::Matrix<double, 3, Eigen::Dynamic>& jac,
                         std::vector<int>* active = nullptr, bool rotations = true) const;
  // Adds J^T J (lower triangle only) and J^T r of one 3-row residual to the normal equations,
  // touching only the active columns (much cheaper than a dense update); `active` must be in
  // ascending order (as vertex() gives it).
  void accumulate(const Eigen::Matrix<double, 3, Eigen::Dynamic>& jac,
                  const std::vector<int>& active, const Eigen::Vector3d& r, double weight,
                  Eigen::MatrixXd& jtj, Eigen::VectorXd& jtr) const;
  // Posed joint k and its Jacobian. `active` (optional) receives the joints whose rotation
  // columns are non-zero (its proper ancestors), in the order accumulate() wants.
  Eigen::Vector3d joint(int k, Eigen::Matrix<double, 3, Eigen::Dynamic>& jac,
                        std::vector<int>* active = nullptr) const;
  // Parameters after a step (rotation increments composed down the tree, betas and
  // translation added). Uses only `params`, not the state.
  BodyParams retract(const BodyParams& params, const Eigen::VectorXd& step) const;
  // d(local axis-angle of joint k) / d(world increment at k), at the state (3 x 3); a joint's
  // local rotation does not depend on its ancestors' increments.
  Eigen::Matrix3d localRotationJacobian(int k, const Eigen::Vector3d& local_axis_angle) const;
  const std::array<Eigen::Matrix3d, kNumJoints>& globalRotations() const { return global_; }

 private:
  const BodyModel& model_;
  int nb_;
  std::array<std::vector<int>, kNumJoints> ancestors_;  // self first, then up to the root
  std::array<std::vector<int>, kNumJoints> chain_;      // proper ancestors, ascending
  std::array<Eigen::Matrix<double, 3, Eigen::Dynamic>, kNumJoints> joint_dirs_;  // dJ/db
  // State.
  Eigen::VectorXd betas_;
  std::array<Eigen::Matrix3d, kNumJoints> global_;
  std::array<Eigen::Vector3d, kNumJoints> posed_;
  std::array<Eigen::Matrix<double, 3, 4>, kNumJoints> skin_;
  std::array<Eigen::Matrix<double, 3, Eigen::Dynamic>, kNumJoints> dposed_;  // dP/db
  std::array<Eigen::Matrix<double, 3, Eigen::Dynamic>, kNumJoints> rdj_;     // R_j dJ_j/db
};

}  // namespace hmr

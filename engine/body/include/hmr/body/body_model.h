#pragma once
// A parametric body model in SMPL's layout (see shared/spec/DATA.md) and its forward pass.
//
// Forward (linear blend skinning), for shape betas b and local rotations R_k:
//   shaped  = v_template + shapedirs b            J = J_regressor shaped
//   [posed  = shaped + posedirs vec(R_k - I), k = 1..23]   (optional pose blend shapes)
//   G_0 = [R_0 | J_0],  G_k = G_parent(k) [R_k | J_k - J_parent(k)]
//   v'  = sum_k w_vk G_k [v - J_k ; 1] + transl
// Frames: vertices and joints are in the model frame (metres). For SMPL and OpenBody that is
// SMPL's native frame: x to the body's left, y up, z forward. A dataset in a z-up world carries
// the world_from_model rotation in global_orient, as SMPL-based datasets do.
#include <Eigen/SparseCore>
#include <array>
#include <string>
#include <vector>

#include "hmr/body/body_params.h"
#include "hmr/body/hierarchy.h"
#include "hmr/core/types.h"

namespace hmr {

// SMPL's kinematic tree; kSmplParents[0] = -1.
inline constexpr std::array<int, kNumJoints> kSmplParents = {
    -1, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 9, 9, 12, 13, 14, 16, 17, 18, 19, 20, 21};
extern const std::array<const char*, kNumJoints> kSmplJointNames;
// The left/right counterpart of each joint.
inline constexpr std::array<int, kNumJoints> kMirrorJoint = {
    0, 2, 1, 3, 5, 4, 6, 8, 7, 9, 11, 10, 12, 14, 13, 15, 17, 16, 19, 18, 21, 20, 23, 22};
// The 15 joints LiDAR-HMR predicts and evaluates (Human-M3 order).
inline constexpr std::array<int, 15> kEvalJoints = {0,  1,  2,  4,  5,  7,  8, 12,
                                                    15, 16, 17, 18, 19, 20, 21};

using JointPositions = Eigen::Matrix<double, kNumJoints, 3, Eigen::RowMajor>;

// The model's arrays as stored (SMPL .npz layout, flattened where noted).
struct BodyModelData {
  std::string name;
  Points3 v_template;                                        // V x 3
  Faces3 faces;                                              // F x 3
  Eigen::MatrixXd shapedirs;                                 // 3V x B, row 3 v + c
  Eigen::MatrixXd posedirs;                                  // 3V x 207 or empty
  Eigen::SparseMatrix<double, Eigen::RowMajor> j_regressor;  // 24 x V
  Eigen::SparseMatrix<double, Eigen::RowMajor> weights;      // V x 24, rows sum to 1
  std::array<int, kNumJoints> parents = kSmplParents;
  std::vector<int> mirror;  // optional left/right vertex map (an involution)
  MeshHierarchy hierarchy;  // vertex hierarchy; built from `faces` when not stored
};

struct BodyOutput {
  Points3 vertices;                                   // V x 3, model frame + transl
  JointPositions joints;                              // posed joints + transl
  std::array<Eigen::Matrix3d, kNumJoints> rotations;  // global joint rotations
};

// Joint transforms of a posed skeleton: posed joints, global rotations and, per joint, the
// 3x4 skinning transform that maps rest-pose points to posed points.
struct PosedSkeleton {
  JointPositions joints;
  std::array<Eigen::Matrix3d, kNumJoints> rotations;
  std::array<Eigen::Matrix<double, 3, 4>, kNumJoints> skin;
};

// Forward kinematics from rest joints and local rotations (no translation).
PosedSkeleton poseSkeleton(const std::array<int, kNumJoints>& parents,
                           const JointPositions& rest_joints,
                           const std::array<Eigen::Matrix3d, kNumJoints>& local_rotations);
// Linear blend skinning of rest vertices with V x 24 weights, plus a translation.
Points3 skinVertices(const Points3& rest,
                     const Eigen::SparseMatrix<double, Eigen::RowMajor>& weights,
                     const PosedSkeleton& skeleton,
                     const Eigen::Vector3d& transl = Eigen::Vector3d::Zero());

struct ForwardOptions {
  bool pose_blend_shapes = true;  // use posedirs when the model has them
  bool vertices = true;           // false: joints only (cheaper)
};

using JointRotations = std::array<Eigen::Matrix3d, kNumJoints>;
// Local rotations (parent_global^T global; the root's is its global one) from global ones.
JointRotations localFromGlobal(const std::array<int, kNumJoints>& parents,
                               const JointRotations& global);

// Mirrors parameters left/right (x -> -x in the model frame): left and right joints swap, each
// axis-angle (x, y, z) becomes (x, -y, -z) and the translation's x changes sign.
BodyParams mirrorParams(const BodyParams& params);

class BodyModel {
 public:
  // Validates the arrays (throws hmr::InputError naming the field) and precomputes the joint
  // regression of the template and shape directions.
  explicit BodyModel(BodyModelData data);

  const BodyModelData& data() const { return data_; }
  int numVertices() const { return static_cast<int>(data_.v_template.rows()); }
  int numBetas() const { return static_cast<int>(data_.shapedirs.cols()); }
  bool hasPoseBlendShapes() const { return data_.posedirs.size() > 0; }

  // Rest vertices for shape `betas` (extra betas beyond numBetas() are ignored, missing are 0).
  Points3 shapedVertices(const Eigen::VectorXd& betas) const;
  JointPositions restJoints(const Eigen::VectorXd& betas) const;
  // d(rest joint)/d(betas): 72 x B, row 3 k + c is coordinate c of joint k.
  const Eigen::MatrixXd& jointShapeDirs() const { return j_shapedirs_; }
  // Joints regressed from any mesh with this model's topology.
  JointPositions regressJoints(const Points3& vertices) const;

  // The parameters of the same body after the rigid motion x -> r x + t of its posed mesh.
  BodyParams transformParams(const BodyParams& params, const Eigen::Matrix3d& r,
                             const Eigen::Vector3d& t) const;

  BodyOutput forward(const BodyParams& params, const ForwardOptions& options = {}) const;
  std::vector<BodyOutput> forward(const std::vector<BodyParams>& batch,
                                  const ForwardOptions& options = {}) const;

 private:
  Eigen::VectorXd fitBetas(const Eigen::VectorXd& betas) const;

  BodyModelData data_;
  JointPositions j_template_;
  Eigen::MatrixXd j_shapedirs_;  // 72 x B
};

}  // namespace hmr

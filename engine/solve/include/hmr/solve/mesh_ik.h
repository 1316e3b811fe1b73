#pragma once
// MeshIK: body-model parameters from a free-form mesh with the model's topology (LiDAR-HMR,
// Algorithm 1), analytic and batched.
//
// Pose: joints are visited in kinematic order; joint k's global rotation is the weighted
// orthogonal Procrustes solution (SVD, det fixed to +1) over the vertices whose skinning weight
// for k exceeds 0.85 (lower thresholds if fewer than 8 vertices qualify), rotating
// x - J_k (rest) onto y - P_k (target, P_k the joint position implied by the parent chain);
// the root solves rotation and translation together. Before each solve, the other joints'
// share of every vertex (sum over j != k of w_j T_j x) is removed from the target, using the
// latest transforms; a few sweeps make the solution exact on meshes the model can produce.
// Local rotation = parent_global^T global. Translation from the root joint.
// Shape: closed-form least squares. With the rotations fixed the posed mesh is linear in the
// betas and the translation (rest vertices and joints are linear in betas), so one small
// linear solve (ridge lambda on the betas) gives both; pose and shape alternate. This needs no
// training and is exact on model meshes (the reference's learned MLP head is not).
// Rotations come from free rigid fits (rotation about the part's centroid), which wrong bone
// lengths do not bias, so the first pose estimate is good before the shape is known.
// Finally a few Levenberg-Marquardt steps on all parameters at once (over a sample of each joint's
// vertices) remove what the alternation leaves: pose and shape are coupled, and alternating
// converges only linearly. Given joint positions (e.g. the PRN's, which are more accurate than a
// network's mesh) join those steps as residuals (P_k - j_k) / joint_sigma_m beside the vertices'
// (v_i - m_i) / vertex_sigma_m, with optional priors: betas ~ N(0 or a given mean, 1 /
// polish_shape_weight^2), local rotations (axis-angle, not the root's) ~ N(0, 1 /
// polish_pose_weight^2) (on the network's meshes the pose prior lowered MPVPE and MPERE: README,
// Learned engine). The re-posed mesh is smooth by construction (what lowers MPERE on network
// output). Throws hmr::InputError when the mesh's vertex count differs from the model's.
#include <memory>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

#include "hmr/body/body_model.h"
#include "hmr/body/keypoints.h"
#include "hmr/core/executor.h"
#include "hmr/solve/lbs_jacobian.h"

namespace hmr {

template <class T>
class JsonFields;  // hmr/io/json_file.h

struct MeshIkOptions {
  double weight_threshold = 0.85;
  int min_vertices = 8;
  int pose_sweeps = 1;
  int shape_rounds = 1;       // pose-shape alternations (0: keep the given betas)
  int polish_iterations = 3;  // Levenberg-Marquardt steps on all parameters at the end (at most)
  int polish_vertices_per_joint = 6;
  double shape_ridge = 1e-6;  // lambda, in units of the normal matrix's mean beta diagonal
  // Polish residual scales (without a shape prior only their ratio matters).
  double vertex_sigma_m = 0.05;
  double joint_sigma_m = 0.05;
  double polish_shape_weight = 0;  // betas ~ N(0, 1 / w^2) in the polish (0: no prior)
  double polish_pose_weight = 0;   // local rotations (not the root's) ~ N(0, 1 / w^2) rad
  std::string Check() const;       // "" when valid, else what is wrong (hmr/core/error.h)
  bool operator==(const MeshIkOptions&) const = default;
};
// As JSON, every field by its name; reading starts from the defaults, takes the keys present and
// checks the result (hmr::InputError naming `what` and the key; unknown keys are refused).
nlohmann::json toJson(const MeshIkOptions& options);
MeshIkOptions meshIkOptionsFromJson(const nlohmann::json& json, const std::string& what);
const JsonFields<MeshIkOptions>& meshIkOptionsFields();

struct MeshIkResult {
  BodyParams params;
  Points3 vertices;        // the model's mesh for `params`
  double rms_error_m = 0;  // RMS distance between `vertices` and the input
};

// MeshIk shares ownership of its model (a copy when given a reference), so reloading the
// caller's model never leaves it dangling.
class MeshIk {
 public:
  explicit MeshIk(std::shared_ptr<const BodyModel> model, MeshIkOptions options = {});
  explicit MeshIk(const BodyModel& model, MeshIkOptions options = {});
  // `betas` (optional) starts the shape, or fixes it when shape_rounds == 0. `joints`
  // (optional): the joints of non-zero weight join the polish, each residual scaled by the
  // square root of its weight (nothing changes when polish_iterations == 0). Throws
  // hmr::InputError for a non-finite joint of non-zero weight.
  // `shape_mean` (optional) centres the polish's betas prior instead of 0 (e.g. a network's
  // shape estimate); with it the polish refines the betas even when shape_rounds == 0.
  MeshIkResult solve(const Points3& mesh, const Eigen::VectorXd* betas = nullptr,
                     const KeypointSet* joints = nullptr,
                     const Eigen::VectorXd* shape_mean = nullptr) const;
  // The polish alone, from `start` (e.g. another MeshIk's answer, to continue it under other
  // priors); the same errors as solve().
  MeshIkResult refine(const Points3& mesh, const BodyParams& start,
                      const KeypointSet* joints = nullptr,
                      const Eigen::VectorXd* shape_mean = nullptr) const;
  // A batch, in parallel on `executor` (null: the shared pool); a worker's exception reaches
  // the caller.
  std::vector<MeshIkResult> solve(const std::vector<Points3>& meshes,
                                  Executor* executor = nullptr) const;
  // Vertices that drive each joint's rotation.
  const std::vector<int>& vertexSet(int joint) const {
    return sets_[static_cast<std::size_t>(joint)];
  }

 private:
  std::shared_ptr<const BodyModel> owned_;
  const BodyModel& model_;  // *owned_
  MeshIkOptions options_;
  std::array<std::vector<int>, kNumJoints> sets_;
  // Betas and translation for fixed global rotations (linear least squares).
  void solveShape(const std::array<Eigen::Matrix3d, kNumJoints>& global, const Points3& mesh,
                  Eigen::VectorXd& betas, Eigen::Vector3d& root) const;
  std::vector<int> polish_vertices_;
  void checkInputs(const Points3& mesh, const KeypointSet* joints) const;
  BodyParams polish(const Points3& mesh, BodyParams params, const KeypointSet* joints,
                    const Eigen::VectorXd* shape_mean) const;
  MeshIkResult finish(const Points3& mesh, const BodyParams& params) const;
};

}  // namespace hmr

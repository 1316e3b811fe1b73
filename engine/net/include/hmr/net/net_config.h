#pragma once
// Sizes of the LiDAR-HMR network (PRN + MRN + MeshIK) and of its training run. Plain types only:
// libtorch stays inside engine/net/src.
//
// JSON: every field by its name; reading starts from the defaults, takes the keys present and
// checks the result (hmr::InputError naming `what` and the key; unknown keys are refused).
#include <cstdint>
#include <filesystem>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

#include "hmr/body/body_model.h"

namespace hmr {

inline constexpr int kNetJoints = 15;  // kEvalJoints (hmr/body/body_model.h)

struct NetConfig {
  int num_points = 1024;   // points per crop after resampling
  int point_tokens = 128;  // point features that join the refinement and MRN attention
  std::vector<int> channels = {32, 64, 96};  // PRN backbone stages (full res, pooled, pooled)
  std::vector<double> grid_m = {0.1, 0.2};   // grid-pooling cell between stages
  int neighbours = 16;                       // k of the grouped vector attention
  int groups = 4;                            // attention groups (divides every channel count)
  int token_dim = 64;                        // refinement / MRN token width
  int heads = 4;                             // divides token_dim
  int attention_max_vertices = 600;          // MRN levels with more vertices skip attention
  int embed_max_vertices = 2000;  // levels up to this size get a learned vertex embedding
  double vote_keep = 0.6;         // a point votes when p_background < keep and max p > keep
  double vote_min_mass = 0.5;     // a joint with less total vote weight counts as not voted
  int ik_pose_sweeps = 2;         // MeshIK layer: Procrustes sweeps per round
  int ik_shape_rounds = 2;        // MeshIK layer: pose-shape alternations
  // Inference only (infer(); training's layer does not polish): Levenberg-Marquardt steps after
  // the MeshIK on the MRN mesh's vertices and the PRN's 15 joints together (hmr/solve/mesh_ik.h),
  // with these residual scales and prior weights on the betas and the local rotations. 0 steps:
  // the paper's MeshIK.
  int ik_polish_iterations = 12;
  double ik_vertex_sigma_m = 0.1;
  double ik_joint_sigma_m = 0.01;
  double ik_shape_weight = 1;
  // The second polish (from the first's answer, NetResult::free_params): local rotations (not the
  // root's) ~ N(0, 1 / ik_pose_weight^2) rad, and this prior weight on the betas.
  double ik_pose_weight = 3;
  double ik_prior_shape_weight = 3;
  // Inference only: the PRN also sees the crop mirrored left to right, and its joints and
  // segmentation are the mean of both (the mirrored copy's brought back, left and right swapped).
  bool flip_test = true;
  // "mrn": the coarse-to-fine MRN; "direct": the paper's ablation baseline, the full mesh
  // regressed at once by an MLP from the pooled PRN features and the PRN joints.
  std::string mesh_head = "mrn";
  // A shape head (the reference's MeshIK regresses the betas with a small MLP): the betas from
  // the PRN joints' pairwise distances, the MRN's coarsest level's pairwise distances, each
  // joint's points' mean distance from it (girth) and pooled point features, trained in stage 3
  // (TrainConfig::shape_steps) on the frozen PRN and MRN. With it MeshIK starts from its betas (the
  // alternation keeps them) and both polishes' betas priors (ik_shape_weight,
  // ik_prior_shape_weight) are centred on them instead of 0.
  bool shape_head = false;
  std::string Check() const;
  bool operator==(const NetConfig&) const = default;
};

nlohmann::json toJson(const NetConfig& config);
NetConfig netConfigFromJson(const nlohmann::json& json, const std::string& what);

// Sensor augmentation and crop making for training (the app's data source reads these).
struct TrainDataConfig {
  std::vector<std::string> sensors = {"hdl64e", "vlp16", "vls128", "waymo64"};
  double min_distance_m = 3, max_distance_m = 35;
  double perturb_beams_deg = 0.3;  // per-beam elevation jitter (uniform +-)
  double perturb_azimuth = 0.3;    // azimuth step scaled by 1 +- this
  double perturb_mount_m = 0.3;    // mount height +- this
  double max_dropout = 0.5;        // random point dropout in [0, max]
  // Share of samples seen by a randomly drawn sensor (hmr/sim/sensor.h randomSensor) instead of
  // one of `sensors`; every sample then loses 0 .. max_ring_dropout of its beams (dropBeams), and
  // the built-ins are tilted by up to +-perturb_pitch_deg and +-perturb_roll_deg.
  // Poses: "subject" (train on the train split, validate on val; hmr/sim/pose_sampler.h) or
  // "index-fifth" (the earlier split: fifth-train and fifth-held-out).
  std::string split = "subject";
  double random_sensors = 0;
  double max_ring_dropout = 0;
  double perturb_pitch_deg = 0, perturb_roll_deg = 0;
  double occluder_probability = 0.3;
  double ground_points = 0.5;  // probability of adding ground remnants to the crop
  int min_points = 5;
  std::string Check() const;
  bool operator==(const TrainDataConfig&) const = default;
};

struct TrainConfig {
  NetConfig net;
  TrainDataConfig data;
  std::uint64_t seed = 1;
  int threads = 2;
  int prn_steps = 2000;  // stage 1: PRN pretraining
  int e2e_steps = 4000;  // stage 2: end to end
  int prn_batch = 16;
  int e2e_batch = 4;
  double lr = 5e-4;  // Adam's learning rate in stage 1
  // Stage 2 starts lower: at stage 1's rate its batches (smaller, with the mesh losses) undid
  // much of the PRN pretraining (validation PRN MPJPE 17.7 -> 28.5 cm in the first 250 steps).
  double e2e_lr = 2.5e-4;
  // Share of the mesh losses' gradient that reaches the PRN in stage 2 (the PRN's own losses
  // always train it). At 1 (the paper's plain end-to-end stage) the mesh losses, about 5x the
  // PRN's, undid the pretraining: validation PRN MPJPE 13.2 -> 28.6 cm in 500 steps, at
  // e2e_lr 3e-4. 0 stops their gradient at the PRN's outputs.
  double e2e_prn_gradient = 0;
  // Gradual unfreezing: the share rises linearly from 0 to e2e_prn_gradient over this fraction
  // of stage 2 (0: from its first step).
  double e2e_prn_gradient_ramp = 0;
  // Stage 3: the shape head alone (net.shape_head) on the frozen PRN and MRN, Adam at shape_lr
  // (lr_halve_at applies to it too), loss the rest-pose vertex error (m) plus the relative
  // edge-length error (MPERE's shape part) of its betas.
  int shape_steps = 0;
  int shape_batch = 16;
  double shape_lr = 1e-3;
  std::vector<double> lr_halve_at = {0.2, 0.4};  // fractions of each stage (PRN, then e2e)
  int checkpoint_steps = 200;
  double checkpoint_minutes = 10;
  int log_steps = 10;
  int val_steps = 200;  // validation every this many steps (and at the end)
  int val_samples = 32;
  std::string Check() const;
  bool operator==(const TrainConfig&) const = default;
};

nlohmann::json toJson(const TrainConfig& config);
TrainConfig trainConfigFromJson(const nlohmann::json& json, const std::string& what);

// A hash of the body model's template vertices and faces (16 hex digits); weights record it.
std::string bodyModelHash(const BodyModel& model);

// `count` indices into a crop of `n` points (n >= 1): a random subset when n >= count, else
// every point once plus random duplicates. Deterministic in `seed`.
std::vector<int> resampleIndices(std::size_t n, std::size_t count, std::uint64_t seed);

}  // namespace hmr

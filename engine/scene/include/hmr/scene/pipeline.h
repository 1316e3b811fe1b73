#pragma once
// The per-frame pipeline: find the people in a frame, crop each, reconstruct its body, and the
// results as versioned JSON ("hmr-run-frame", version 1):
//   {"format": "hmr-run-frame", "version": 1, "id", "source", "reader", "points",
//    "dropped_non_finite", "ground_points", "finder": "clusters" | "boxes" | "seeds" | "segmented",
//    "body_model", "timings_ms": {"read", "localize", "reconstruct", "total"},
//    "persons": [{"id", "box": {"center", "size", "yaw"}, "num_points", "distance",
//                 "joints": [[x, y, z] x 24] (SMPL order, sensor frame),
//                 "global_orient", "body_pose", "betas", "transl" (smplx keys, sensor frame),
//                 "engine": "smplify-cloud" | "smplify-cloud+keypoints" | "lidar-hmr" |
//                           "lidar-hmr+fit" | "lidar-hmr+fit+keypoints",
//                 "network_confidence" (learned engines: mean person confidence),
//                 "person_score", "verifier_score" (-1: not verified), "explained_share",
//                 "self_check_mpere": MPERE of the mesh against its own rest-pose edges (0 for
//                                      a perfect articulated body; large = distorted mesh),
//                 "fit": {"termination", "iterations", "final_cost"}, "annotation_id",
//                 "track_id" (sequences, hmr/scene/track.h), "frame_body" (the engine's own
//                 body where the track stage replaced it: smplx keys), "seconds"}]}
// All coordinates in the file's own coordinates (metres, z up): the engine works relative to
// the frame's origin (PointCloud::origin) and the JSON adds it back, so georeferenced scans
// keep millimetres. The JSON also holds "origin" ([x, y, z]); reading subtracts it again.
//
// Engines (PipelineOptions::engine, "engine" in the result JSON):
// - smplify-cloud: Smplify-Cloud (hmr/solve/fit.h) from the crop's points, plus the
//   annotation's keypoints when the dataset has them ("smplify-cloud+keypoints"). A points-only
//   fit cannot tell front from back by itself: it starts upright from `heading_starts` headings
//   and keeps the lowest cost.
// - lidar-hmr: the learned network (PRN -> MRN -> MeshIK; engine/net). The scene layer does not
//   link libtorch: the caller passes the network as a BodyNetwork (hmr-net does).
// - lidar-hmr+fit: the network, then Smplify-Cloud from its body, its joints (as keypoints) and
//   the points: the paper's pseudo-label recipe applied at inference.
// A refit (`init` given: the studio's edits) is always Smplify-Cloud from `init`.
#include <functional>
#include <nlohmann/json_fwd.hpp>
#include <optional>
#include <string>
#include <vector>

#include "hmr/body/body_model.h"
#include "hmr/core/control.h"
#include "hmr/scene/localize.h"
#include "hmr/solve/fit.h"
#include "hmr/solve/pose_prior.h"

namespace hmr {

enum class PersonFinder { kClusters, kBoxes, kSeeds };
enum class PersonEngine { kSmplifyCloud, kLidarHmr, kLidarHmrFit };
const char* engineName(PersonEngine engine);  // "smplify-cloud", "lidar-hmr", "lidar-hmr+fit"

// The learned engine's answer for one crop, in the crop's coordinates.
struct NetworkBody {
  BodyParams params;
  JointPositions joints = JointPositions::Zero();  // of the MeshIK body
  Points3 vertices;
  // The PRN's joints (kEvalJoints order); more accurate than the mesh's where the network has
  // them (`has_prn_joints`).
  using EvalJoints =
      Eigen::Matrix<double, static_cast<int>(kEvalJoints.size()), 3, Eigen::RowMajor>;
  EvalJoints prn_joints = EvalJoints::Zero();
  bool has_prn_joints = false;
  double person_confidence = 0;         // mean over the crop's points of 1 - p(background)
  std::vector<float> point_confidence;  // per crop point, 1 - p(background); empty: unknown
};
// lidar-hmr+fit's keypoints: `given` (a dataset's) where set; for the others the PRN's joints
// (or the mesh's where it has none), with weight `weight`.
KeypointSet networkKeypoints(const NetworkBody& net, const KeypointSet& given, double weight);
// The network on a crop; throws hmr::InputError for a crop it cannot take. Called from the
// frame's worker threads at once: it must be thread-safe.
using BodyNetwork = std::function<NetworkBody(const PointCloud& crop)>;

class PersonVerifier;  // hmr/scene/verify.h

// The threshold on person_score that hmr run uses (chosen on generated street scenes and the
// real frames of ../shared/realdata; README "Verification").
inline constexpr double kDefaultMinPersonScore = 0.75;
inline constexpr int kDefaultMinPersonPoints = 20;

struct PipelineOptions {
  LocalizeOptions localize;
  PersonFinder finder = PersonFinder::kClusters;
  std::vector<Eigen::Vector3d> seeds;  // for kSeeds, in the file's coordinates
  FitOptions fit;
  int heading_starts = 4;
  int engine_points = 1024;   // crops are resampled to this many points (no padding for the fit)
  int min_points = 10;        // fewer points: no body, unless 3+ keypoints place it (the fit)
  bool use_keypoints = true;  // fit the annotation's keypoints when present
  PersonEngine engine = PersonEngine::kSmplifyCloud;
  // lidar-hmr+fit: the network's joints as keypoints, with this sigma (metres).
  double network_joint_sigma_m = 0.05;
  // Verification (clusters finder only; given boxes and seeds are persons): candidates whose
  // verifier score, or reconstructed persons whose person_score, is below this are dropped from
  // the frame's result (their cluster stays in FrameResult::clusters). 0 keeps every candidate.
  double min_person_score = kDefaultMinPersonScore;
  // Clusters finder: a candidate with fewer points is too sparse to judge (the verifier and a
  // body would be guesses): it is reported in FrameResult::candidates, never as a person. At 20,
  // every labelled pedestrian of the shared real frames with 20 points or more can be found.
  int min_person_points = kDefaultMinPersonPoints;
  std::string Check() const;  // "" when valid, else what is wrong (hmr/core/error.h)
  bool operator==(const PipelineOptions&) const = default;
};
// As JSON, every field by its name: "localize" and "fit" nested as objects, "finder" as
// "clusters" | "boxes" | "seeds", "seeds" as [[x, y, z], ...]. Reading starts from the
// defaults, takes the keys present and checks the result (hmr::InputError naming `what` and
// the key; unknown keys are refused).
nlohmann::json toJson(const PipelineOptions& options);
PipelineOptions pipelineOptionsFromJson(const nlohmann::json& json, const std::string& what);
const JsonFields<PipelineOptions>& pipelineOptionsFields();

// One person. Coordinates relative to the frame's origin (`crop.origin`).
struct PersonResult {
  int id = 0;
  Box3 box;
  int num_points = 0;
  double distance = 0;
  bool reconstructed = false;
  BodyParams params;
  JointPositions joints = JointPositions::Zero();
  Points3 vertices;  // the body mesh (empty unless reconstructed; not in the JSON)
  std::string engine;
  double self_check_mpere = 0;
  // Share of the crop's points within 5 cm of the body's surface vertices (15 cm for the
  // network's unfitted body, engine lidar-hmr): near 1 when the body explains the points, low
  // for a pole or a bush fitted as a person.
  double explained_share = 0;
  // The verifier's P(person) for the candidate (-1: not verified: given boxes, seeds,
  // segmented frames, or no verifier).
  double verifier_score = -1;
  // Evidence that this is a person, in [0, 1]: personScore(verifier_score, explained_share).
  // Found persons below PipelineOptions::min_person_score are dropped.
  double person_score = 0;
  // The learned engine's mean per-point person confidence (-1 without the network).
  double network_confidence = -1;
  FitSummary fit;
  int annotation_id = -1;
  // The person's track in a sequence (hmr/scene/track.h; "track_id" in the JSON, -1: none).
  int track_id = -1;
  // The engine's own body for this frame when the track stage replaced `params` (one shape
  // per track, the temporal refinement): "frame_body" in the JSON (smplx keys).
  std::optional<BodyParams> frame_params;
  double seconds = 0;
  PointCloud crop;  // the points the engine saw (not in the JSON)
};

struct FrameResult {
  std::string id, source, reader, finder, body_model;
  std::size_t points = 0, dropped_non_finite = 0, ground_points = 0;
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();  // the frame's origin (file coordinates)
  std::vector<PersonResult> persons;
  // Person-sized clusters with fewer than PipelineOptions::min_person_points points: candidates,
  // not persons (no body, no score). In the JSON as "candidates": [{"box", "num_points",
  // "distance"}], file coordinates.
  struct SparseCandidate {
    Box3 box;
    int num_points = 0;
    double distance = 0;
  };
  std::vector<SparseCandidate> candidates;
  double read_ms = 0, localize_ms = 0, reconstruct_ms = 0;
  // kConverged when every person was processed; kCancelled when the job was cancelled (the
  // persons not reached have reconstructed == false).
  Termination termination = Termination::kConverged;
  // For viewers (not in the JSON): the frame's ground mask (one per point; empty for a
  // segmented single person) and every cluster found (point indices), persons or not.
  std::vector<char> is_ground;
  std::vector<std::vector<int>> clusters;
};
// lidar-hmr+fit's refinement: one Smplify-Cloud fit (options.fit) from the network's body,
// with networkKeypoints(given) at sigma options.network_joint_sigma_m and the points. What hmr
// run and hmr eval's fit row do.
FitResult fitFromNetwork(const BodyModel& model, const PosePrior* prior, const NetworkBody& net,
                         const KeypointSet& given, const std::vector<Eigen::Vector3f>& points,
                         const PipelineOptions& options, const Control& control = {});

// The engine on one person's crop (the studio's click-to-add and refit): Smplify-Cloud from
// the points, plus `annotation`'s keypoints when it has at least 5 and options.use_keypoints;
// from `init` when given (a refit), else from options.heading_starts headings. The id, box and
// distance come from the crop; the result is the same as hmr run's for that person. Cancelling
// ends the fit early (fit.termination == kCancelled). `network` is needed (InputError without
// it) when options.engine is a learned one.
PersonResult reconstructPerson(const BodyModel& model, const PosePrior* prior, const Crop& crop,
                               const PersonAnnotation* annotation, const BodyParams* init,
                               const PipelineOptions& options, const Control& control = {},
                               const BodyNetwork& network = {});

// Finds and reconstructs every person of a frame, persons in parallel on control's pool.
// Progress: persons done of persons found. Exceptions from workers reach the caller.
// With a verifier, the clusters finder's candidates are scored before they are reconstructed
// (hmr/scene/verify.h) and those below options.min_person_score are not reconstructed.
FrameResult processFrame(const Frame& frame, const BodyModel& model, const PosePrior* prior,
                         const PipelineOptions& options, const Control& control = {},
                         const BodyNetwork& network = {}, const PersonVerifier* verifier = nullptr);

// The person score: the verifier's probability (1 when not verified) times the fit's evidence,
// the share of points the body explains mapped from [0.2, 0.6] to [0, 1]: a safety net for
// bodies that explain almost nothing. (Measured on generated street scenes: a mapping from
// [0.4, 0.8] cost 16 of 399 true persons at 25-30 m, whose lidar-hmr+fit bodies explain 44-55%
// of their points at 5 cm, to remove 7 false ones; a penalty on betas far outside the prior
// dropped two true close persons fitted with max |beta| 4.4 and 5.4 and no false one.)
double personScore(double verifier_score, double explained_share);
// PersonResult::self_check_mpere of a body: MPERE of `vertices` against the rest pose of
// `params`' betas.
double selfCheckMpere(const BodyModel& model, const BodyParams& params, const Points3& vertices);

inline constexpr int kFrameResultVersion = 1;
nlohmann::json frameResultToJson(const FrameResult& result);
// Throws InputError naming `what` when the JSON is not a version-1 frame result.
FrameResult frameResultFromJson(const nlohmann::json& json, const std::string& what);

}  // namespace hmr

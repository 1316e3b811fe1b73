#pragma once
// Sequences: the persons of consecutive frames linked into tracks, one shape per track, and a
// temporal refinement of each track's bodies. hmr run does this after the frames of a sequence
// (a frame's sequence is its id up to the last '/'); the studio calls the same functions.
//
// Tracking (linkTracks): each track carries a constant-velocity Kalman filter on the ground
// position of its person (x, y and their velocities, white-noise acceleration). Every frame,
// the tracks are predicted, and the frame's persons assigned to them by an optimal assignment
// (the Hungarian method, hungarianAssignment) on the distance between a prediction and a
// person's box centre plus a body term (the difference of the box heights), within a gate that
// grows with the prediction's uncertainty. Persons nobody takes start new tracks. A track
// without a person continues on the frame's sparse candidates (FrameResult::candidates: a
// person seen by too few points) and survives `max_misses` frames without either (occlusion,
// low-score frames), then ends. Track ids count from 1 in order of birth.
//
// One shape per track (applyTrackShape): the track's betas are the per-component weighted
// median of its frames' betas (weights: points x person score), robust to a few badly fitted
// frames; every body of the track then takes them.
//
// Temporal refinement (refineTemporal, hmr run --temporal): per track, a body that faces
// against the direction it walks (faster than `walking_speed` along its path, smoothed with
// `path_smoothing`) is turned round (a front/back flip). Then the bodies are smoothed in
// position: each frame's joints and mesh vertices solve a banded least-squares problem: stay
// close to each frame's body, weighted by its evidence (points up to 1,000 times score: near
// people, whose bodies the network gets right frame by frame, are smoothed less), with a
// penalty `pose_smoothing` on their jerk (third difference; `pose_order` 2: acceleration),
// iteratively reweighted (Cauchy, on the frame's RMS joint distance) so that a frame far from
// its neighbours (a flip, a limb swap) is outvoted; a frame still more than 3 Cauchy scales
// off (24 cm RMS) takes its neighbours' smoothed body whole. Each frame's body is then MeshIK's
// (hmr/solve/mesh_ik.h) on its smoothed mesh and joints (with the track's betas kept when the
// track has one shape). Smoothing positions, not joint rotations, keeps what the network gets
// right: its bodies' joint rotations compensate each other (a twist of the spine against one
// of the hip), and smoothing them one by one (an earlier version) made MPJPE worse; smoothing
// the translations apart (another) flattened the sway and bob of every step
// (docs/accuracy.md#sequences). Last, where the frames' points are given (TrackPoints: hmr run
// reads each frame again; the studio's Smooth has them loaded), each smoothed body is fitted to its
// person's points (Smplify-Cloud, hmr/solve/fit.h, with the engine's fit options, from the
// smoothed body, its joints as keypoints at `fit_joint_weight`): the smoothing removes the
// network's frame-to-frame noise and flips, and the points then correct what it cannot (a
// limb the network put wrong in every frame). The smoothed joints are a better start and
// guide than the network's own: fitting each frame first (lidar-hmr+fit) and then running the
// stage measured no better (docs/accuracy.md#sequences).
//
// The refined bodies replace PersonResult::params / joints / vertices; the engine's own body
// for the frame stays in PersonResult::frame_params ("frame_body" in the result JSON), so
// running the stage again (a resumed run) starts from the engine's bodies, not its own output.
#include <Eigen/Core>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

#include "hmr/body/body_model.h"
#include "hmr/frame/frame.h"
#include "hmr/scene/pipeline.h"

namespace hmr {

template <class T>
class JsonFields;  // hmr/io/json_file.h

struct TrackOptions {
  bool enabled = true;              // link the persons of sequences (2+ frames) into tracks
  double frame_time_s = 0.1;        // 10 Hz unless the dataset says otherwise
  double gate_m = 1.2;              // largest distance of a person from a track's prediction
  double acceleration_sigma = 2.0;  // m/s^2, the Kalman filter's process noise
  double measurement_sigma_m = 0.1;
  double height_weight = 1.0;  // cost per metre of box height difference
  int max_misses = 10;         // frames a track survives unseen (1 s at 10 Hz)
  // One shape per track (applyTrackShape; refineTemporal then keeps the track's betas). Off by
  // default: the median of the network's per-frame betas measured slightly worse than the
  // per-frame betas, with and without the temporal refinement (docs/accuracy.md#sequences).
  bool shape = false;
  bool temporal = false;  // refineTemporal (hmr run --temporal)
  // The refinement's penalty on the jerk of the joints and vertices, relative to the data term
  // of a frame seen by 100 points with score 1. At 1 (third difference) a 1 Hz gait at 10 Hz
  // keeps 95% of its swing for such a frame while jitter that alternates from frame to frame
  // is cut 65-fold; chosen on one tuning sequence (seed 4242, docs/accuracy.md#sequences).
  // 0: no pose smoothing (the turn-round only).
  double pose_smoothing = 1.0;
  int pose_order = 3;           // the smoothed difference of the pose: 2 acceleration, 3 jerk
  double path_smoothing = 4.0;  // the path's (acceleration), for the walking direction only
  // Faster than this (m/s) along its path, a body facing backwards is turned round.
  double walking_speed = 0.5;
  // The weight of the smoothed joints as keypoints in the refinement's fit to the points
  // (relative to the fit's keypoint_sigma_m: 0.2 is 5 times that sigma, 10 cm by default).
  // 0: no fit to the points.
  double fit_joint_weight = 0.2;
  std::string Check() const;  // "" when valid, else what is wrong (hmr/core/error.h)
  bool operator==(const TrackOptions&) const = default;
};
nlohmann::json toJson(const TrackOptions& options);
TrackOptions trackOptionsFromJson(const nlohmann::json& json, const std::string& what);
const JsonFields<TrackOptions>& trackOptionsFields();

// Rows: workers (tracks), columns: jobs (persons); cost[i][j] >= kNoAssignment means not
// allowed. Returns for each row the column it takes (-1: none), minimising the summed cost.
inline constexpr double kNoAssignment = 1e17;
std::vector<int> hungarianAssignment(const Eigen::MatrixXd& cost);

struct Track {
  int id = 0;
  // The frames (indices into the sequence given to linkTracks) and the person (index into
  // that frame's persons) of each observation, in time order.
  std::vector<std::size_t> frames;
  std::vector<std::size_t> persons;
  double mean_points = 0, mean_score = 0;
  Eigen::VectorXd betas;    // the track's shape (after applyTrackShape)
  double betas_spread = 0;  // RMS distance of its frames' betas from `betas`
  int misses = 0;           // frames between first and last without a person
};

// Links the persons of one sequence (frames in time order) into tracks and sets
// PersonResult::track_id. Only reconstructed persons take part; others keep track_id -1.
std::vector<Track> linkTracks(std::vector<FrameResult>& frames, const TrackOptions& options);
// Gives each track its shape (Track::betas, betas_spread) and every body of the track that
// shape (params.betas, joints and vertices recomputed).
void applyTrackShape(std::vector<FrameResult>& frames, std::vector<Track>& tracks,
                     const BodyModel& model);
// What the refinement's fit to the points needs: `points[f][p]`, the points of person p of
// frame f of the frames refined (the person's crop, frame coordinates as its body; an empty
// list, or a frame or person past the end: that body is not fitted), the pose prior and the
// fit's options.
struct TrackPoints {
  std::vector<std::vector<std::vector<Eigen::Vector3f>>> points;
  const PosePrior* prior = nullptr;
  FitOptions fit;
};
// The temporal refinement described above; with `points`, the fit to them too (the fits run on
// control's pool and report progress as "fits"; cancelled, the bodies not yet fitted stay
// smoothed).
void refineTemporal(std::vector<FrameResult>& frames, const std::vector<Track>& tracks,
                    const BodyModel& model, const TrackOptions& options,
                    const TrackPoints* points = nullptr, const Control& control = {});
// linkTracks, then applyTrackShape (options.shape) and refineTemporal (options.temporal);
// first puts back the engine's own bodies where an earlier run replaced them.
std::vector<Track> trackSequence(std::vector<FrameResult>& frames, const BodyModel& model,
                                 const TrackOptions& options);

// Against ground truth with stable ids (PersonAnnotation::id): CLEAR-MOT and identity counts
// over the persons that count (enough points, within range; as the batch evaluation), and the
// bodies of the matched person-frames.
struct TrackEvaluation {
  int frames = 0, truth = 0, predictions = 0;  // person-frames
  int matches = 0, misses = 0, false_positives = 0;
  int id_switches = 0, fragmentations = 0;
  int truth_tracks = 0, predicted_tracks = 0;
  int idtp = 0;  // person-frames whose track is the true person's track (optimal one-to-one)
  double mota() const;
  double idf1() const;
  int bodies = 0;
  double mpjpe_m = 0, mpvpe_m = 0, pa_mpjpe_m = 0;
  double mpere = 0;  // the paper's mean per-edge relative error of the meshes
  int accel_samples = 0;
  double accel_error_mm = 0;  // mean |a_pred - a_true| of the joints, mm/frame^2
  // Mean |a_true| over the same samples: the error of a body that does not accelerate at all.
  double true_accel_mm = 0;
};
struct TrackEvalOptions {
  int min_points = 50;
  double max_distance_m = 30;
  double match_m = 0.6;
};
// `frames` and `truth` of one sequence, in the same order.
TrackEvaluation evaluateTracks(const std::vector<FrameResult>& frames,
                               const std::vector<std::vector<PersonAnnotation>>& truth,
                               const BodyModel& model, const TrackEvalOptions& options = {});
void mergeTrackEvaluation(TrackEvaluation& into, const TrackEvaluation& part);
nlohmann::json toJson(const TrackEvaluation& evaluation);

// tracks.json ("hmr-tracks", version 1):
//   {"format", "version", "sequences": [{"sequence", "frames": [frame ids],
//     "tracks": [{"track_id", "frames": [frame ids], "persons": [person ids], "first", "last",
//                 "length", "misses", "mean_points", "mean_score", "betas", "betas_spread"}]}]}
struct SequenceTracks {
  std::string sequence;
  std::vector<std::string> frame_ids;
  std::vector<Track> tracks;
  std::vector<std::vector<int>> person_ids;  // per track: PersonResult::id of each observation
};
nlohmann::json tracksToJson(const std::vector<SequenceTracks>& sequences);

// The sequence of a frame id: the id up to its last '/' ("" for none).
std::string sequenceOf(const std::string& frame_id);

}  // namespace hmr

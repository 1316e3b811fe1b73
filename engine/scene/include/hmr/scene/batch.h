#pragma once
// Batch runs: every frame of a file, sequence or dataset folder through the pipeline, one
// result JSON per frame (hmr/scene/pipeline.h) at OUT/<frame id>.json, written atomically.
//  - Sharding: shard i of N (0 <= i < N) takes frames i, i + N, i + 2N, ... of the ordered
//    list, so N machines (GNU parallel, Slurm array jobs) split a dataset without coordinating.
//    With shard_by "sequence", whole sequences are dealt instead (a frame's sequence is its id
//    up to the last '/'; sequence k goes to shard k % N in order of appearance), so that
//    whatever links the frames of a sequence sees all of them in one process.
//  - Merging: mergeBatchSummaries(OUT) checks that the shards' summaries cover every frame of
//    the input exactly once and adds them up (`hmr merge`).
//  - Resumable: a frame whose result file exists and parses is skipped; a killed run is simply
//    started again. Bad frames are reported and skipped (no result is written for them, so a
//    later run retries them).
//  - Evaluation: when the dataset carries ground truth (hmr-scene, Human-M3, LiDARHuman26M,
//    SLOPER4D), results are compared with it: recall per distance band of the persons with at
//    least `eval_min_points` returns, false positives per frame, and MPJPE / PA-MPJPE / MPVPE of
//    the matched bodies (a prediction matches the nearest unmatched true person within 0.6 m).
//  - OUT/summary_<i>_of_<N>.json holds the summary below.
#include <filesystem>
#include <functional>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

#include "hmr/core/control.h"
#include "hmr/frame/reader.h"
#include "hmr/scene/pipeline.h"
#include "hmr/scene/track.h"

namespace hmr {

struct BatchOptions {
  PipelineOptions pipeline;
  ReadOptions read;
  int shard = 0, shards = 1;
  std::string shard_by = "frame";  // "frame" or "sequence"
  bool resume = true;
  int eval_min_points = 50;
  double eval_max_distance_m = 30;
  // Sequences (2+ frames with one sequence name, all in this shard): persons linked into tracks,
  // one shape per track, optionally the temporal refinement (hmr/scene/track.h). The result
  // files are rewritten with track ids, and OUT/tracks.json (tracks_<i>_of_<N>.json when
  // sharded) lists the tracks.
  TrackOptions track;
  std::string Check() const;  // "" when valid, else what is wrong (hmr/core/error.h)
  bool operator==(const BatchOptions&) const = default;
};
// As JSON, every field by its name, "pipeline" and "read" nested as objects; reading starts
// from the defaults, takes the keys present and checks the result (hmr::InputError naming
// `what` and the key; unknown keys are refused).
nlohmann::json toJson(const BatchOptions& options);
BatchOptions batchOptionsFromJson(const nlohmann::json& json, const std::string& what);

struct DistanceBand {
  double from_m = 0, to_m = 0;
  int persons = 0, found = 0;
};

struct Evaluation {
  int frames = 0;         // frames with ground truth
  int truth_persons = 0;  // all annotated persons
  int predictions = 0;
  int false_positives = 0;          // predictions matching no annotated person
  std::vector<DistanceBand> bands;  // eligible persons (>= min points, <= max distance)
  int bodies = 0;                   // matched persons with a true body and a reconstruction
  double mpjpe_m = 0, pa_mpjpe_m = 0, mpvpe_m = 0;  // means over `bodies`
  int eligible() const;
  int found() const;
};

// A frame's persons matched to its annotations: closest pairs first, on the ground distance
// between a person's box centre and the true pelvis (the true box centre when the annotation has
// no body), within `match_m`. Pairs `prefer` (annotation index, person index) accepts are matched
// before all others (CLEAR-MOT keeps last frame's matches while they are within reach).
struct TruthMatch {
  std::vector<int> truth_person;  // per annotation: the matched person's index, or -1
  std::vector<int> person_truth;  // per person: the matched annotation's index, or -1
  std::vector<Eigen::Vector3d> truth_at;
  std::vector<BodyOutput> truth_bodies;  // empty output where the annotation has no body
};
TruthMatch matchToTruth(
    const FrameResult& result, const std::vector<PersonAnnotation>& truth, const BodyModel& model,
    double match_m = 0.6,
    const std::function<bool(std::size_t truth, std::size_t person)>& prefer = {});

// Adds one frame's comparison to `eval` (running means).
void evaluateFrame(const FrameResult& result, const std::vector<PersonAnnotation>& truth,
                   const BodyModel& model, const BatchOptions& options, Evaluation& eval);

// What a shard did with one frame of the input.
struct BatchFrameEntry {
  std::size_t index = 0;  // in the input's ordered frame list
  std::string id;
  std::string status;  // "processed", "existing" (an earlier run's result) or "failed"
  std::size_t persons = 0;
  double localize_ms = 0;  // processed frames only
  bool operator==(const BatchFrameEntry&) const = default;
};

struct BatchSummary {
  std::string layout;
  std::string input;  // the input as given to the run
  int shard = 0, shards = 1;
  std::string shard_by = "frame";
  std::size_t frames_total = 0, frames_in_shard = 0, processed = 0, skipped_existing = 0,
              failed = 0, persons = 0;
  std::vector<std::string> failures;       // "frame id: message"
  std::vector<BatchFrameEntry> frame_log;  // every frame of the shard handled, in order
  std::vector<double> localizeMs() const;  // per processed frame (from frame_log), sorted
  double seconds = 0;
  Evaluation evaluation;
  // The track stage: sequences tracked, their tracks, and against ground truth the tracks
  // (identity counts) and the bodies before (`per_frame`) and after it (`tracked`).
  struct Tracking {
    int sequences = 0, tracks = 0;
    std::string skipped;   // why sequences were not tracked (sharded by frame)
    TrackOptions options;  // what the stage did or, when skipped, what hmr merge will do
    bool evaluated = false;
    TrackEvaluation per_frame, tracked;
    double seconds = 0;
    std::vector<SequenceTracks> tracks_by_sequence;
  } tracking;
  // kConverged when every frame of the shard was handled, kCancelled when the run was
  // cancelled (the summary then covers the frames handled before).
  Termination termination = Termination::kConverged;
};
nlohmann::json batchSummaryToJson(const BatchSummary& summary);
// The summary batchSummaryToJson wrote (hmr::InputError naming `what` and the key).
BatchSummary batchSummaryFromJson(const nlohmann::json& json, const std::string& what);

// Adds one shard's evaluation to another (counts summed, means weighted by their bodies).
void mergeEvaluation(Evaluation& into, const Evaluation& part);

// The shards of a run merged (hmr merge): every OUT/summary_<i>_of_<N>.json read; a frame is
// done when a shard processed it or found its earlier result; it must be done exactly once
// over all summaries. The merged summary adds up counts, evaluations and timings (seconds is
// the sum over the shards, wall_seconds the slowest).
struct MergedRun {
  BatchSummary summary;  // shard 0 of 1, frame_log of every summary
  std::vector<std::filesystem::path> parts;
  std::vector<std::string> missing;     // frames no shard did: id, or "#index" when unknown
  std::vector<std::string> duplicated;  // "id (file, file)"
  double wall_seconds = 0;
  bool complete() const { return missing.empty() && duplicated.empty(); }
};
// hmr::InputError when `dir` holds no summary, an unreadable one, or summaries of inputs of
// different lengths.
MergedRun mergeBatchSummaries(const std::filesystem::path& dir);
// The track stage for a merged run whose shards split sequences (sharded by frame, so each
// shard skipped it): every frame's result read from `dir` in input order, sequences tracked as
// one run would (the shards' track options), results rewritten, DIR/tracks.json written. The
// annotations come from the run's input when it can still be listed, and so do the points of
// the temporal refinement's fit (with `prior`; the engine's default fit options); without the
// input's frames the bodies are smoothed only. hmr merge calls it.
BatchSummary::Tracking trackMergedRun(const std::filesystem::path& dir, MergedRun& run,
                                      const BodyModel& model, const PosePrior* prior = nullptr);
// Shards that dealt whole sequences (--shard-by sequence) tracked their own and wrote
// DIR/tracks_<i>_of_<N>.json beside their summary_<i>_of_<N>.json: the sequences of those of
// `run`'s shards, sorted by name, into DIR/tracks.json (what one run writes). Returns how many
// sequences; 0 (nothing written) when no shard wrote one. hmr::InputError naming the file when
// one is not a tracks file. hmr merge calls it.
std::size_t mergeShardTracks(const std::filesystem::path& dir, const MergedRun& run);
nlohmann::json mergedRunToJson(const MergedRun& run);

// What a batch run tells of each frame as soon as it is done (on the calling thread).
struct FrameOutcome {
  const FrameRef& ref;
  const FrameResult& result;
  const Frame* frame;  // the frame as read; null when the result came from an earlier run
  const std::vector<PersonAnnotation>& truth;  // the dataset's annotations (may be empty)
};
using FrameCallback = std::function<void(const FrameOutcome&)>;

// In memory: the shard's frames through the pipeline, each result handed to `on_frame`; no
// file is written. Frames are processed one after another, the persons of a frame in
// parallel on control's pool; progress counts frames; cancelling stops after the current
// frame's persons (summary.termination == kCancelled).
BatchSummary runBatch(const std::vector<FrameRef>& frames, const BodyModel& model,
                      const std::string& model_name, const PosePrior* prior,
                      const BatchOptions& options, const FrameCallback& on_frame,
                      const Control& control = {}, const BodyNetwork& network = {},
                      const PersonVerifier* verifier = nullptr);

// To files: enumerateFrames(input), results in out_dir as described above, the summary
// written also when the run is cancelled.
BatchSummary runBatch(const std::filesystem::path& input, const std::filesystem::path& out_dir,
                      const BodyModel& model, const std::string& model_name, const PosePrior* prior,
                      const BatchOptions& options, const Control& control = {},
                      const FrameCallback& on_frame = {}, const BodyNetwork& network = {},
                      const PersonVerifier* verifier = nullptr);

}  // namespace hmr

#pragma once
// Training the LiDAR-HMR network: stage 1 pretrains the PRN (joints, votes, offsets,
// segmentation), stage 2 trains everything end to end (plus vertices at every hierarchy level,
// normals, edges, joints from the mesh, MeshIK consistency and the MeshIK mesh), and stage 3
// (when the net has a shape head) trains that head alone on the frozen PRN and MRN.
//
// Data come from a SampleSource, a function of the sample number alone (the app draws crops
// from the person generator with seed mix(seed, i)), so a run is deterministic given the seed
// and the thread count, and resuming needs only the step and sample counters.
// Checkpoints (out/checkpoint.pt: weights, Adam state, counters, config) are written
// atomically every checkpoint_steps steps or checkpoint_minutes; out/train.log gets one JSON
// line per logged step and validation; out/weights.pt holds the weights at the end of the last
// run() (the final ones once every step is done; `--max-steps 0 --resume` writes the current);
// out/prn.pt the weights at the end of stage 1 (for `--from-prn`: mesh-head ablations on one PRN).
//
// Data-parallel (a DistributedConfig with world_size > 1, hmr/net/distributed.h): every rank
// runs a Trainer on the same config and run folder (a shared file system). Each draws only its
// part of every batch (samples [b*r/W, b*(r+1)/W) of the batch, by their global sample numbers,
// so the batch is the one a single process draws) and returns its share of the batch's loss
// (hmr/net/network.h's BatchShare); the gradients are summed with one allreduce per step, so
// every rank applies the same update and the run follows the single-process run to float
// rounding. Rank 0 alone writes the checkpoint, train.log and weights.pt; the checkpoint holds
// global counters, so a run resumes at any world size. Every collective times out (IoError
// naming the rank) instead of hanging when a rank dies; the ranks compare a checksum of their
// weights at every checkpoint step and at the end (logged by rank 0 as weights_checksums).
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "hmr/body/body_model.h"
#include "hmr/core/control.h"
#include "hmr/net/distributed.h"
#include "hmr/net/net_config.h"

namespace hmr {

struct TrainSample {
  std::vector<Eigen::Vector3f> points;  // the crop, sensor frame
  BodyParams params;                    // ground truth, sensor frame
  JointPositions joints;
  Points3 vertices;
};
using SampleSource = std::function<TrainSample(std::uint64_t index)>;

struct TrainStep {
  int step = 0;       // 1-based, over both stages
  std::string stage;  // "prn", "e2e" or "shape"
  double loss = 0;
  std::map<std::string, double> terms;
  double seconds = 0;
};

struct TrainValidation {
  int step = 0;
  double prn_mpjpe_cm = 0;  // refined PRN joints (15)
  double mrn_mpvpe_cm = 0;  // MRN full mesh (stage 2 only)
  double ik_mpvpe_cm = 0;   // MeshIK mesh (stage 2 only)
  // With a shape head (from stage 2 on): the rest-pose vertex and edge errors of its betas, and
  // of the mean shape (betas 0) for comparison.
  double shape_rest_cm = 0;
  double shape_rest_zero_cm = 0;
  double shape_rest_mpere = 0;  // the relative edge-length error of the same rest shapes
  double shape_rest_zero_mpere = 0;
};

struct TrainSummary {
  int steps = 0;
  double seconds = 0;
  Termination termination = Termination::kConverged;
  std::vector<TrainStep> log;  // the steps run by this call
  std::vector<TrainValidation> validations;
};

class Trainer {
 public:
  // Joins the other ranks (world_size > 1) before it returns; InputError when a batch of the
  // config is smaller than the world size.
  Trainer(std::shared_ptr<const BodyModel> model, TrainConfig config, std::filesystem::path out_dir,
          SampleSource train, SampleSource val, const DistributedConfig& distributed = {});
  Trainer(Trainer&&) noexcept;
  Trainer& operator=(Trainer&&) noexcept;
  ~Trainer();

  // Loads out_dir/checkpoint.pt when it exists (true); refuses one made with another config
  // or body model (hmr::InputError).
  bool resume();
  // Stage 2 on another run's PRN, for ablations of the mesh head on one pretrained PRN: copies
  // the PRN's parameters (everything but the mesh head) from a checkpoint or weights file,
  // leaves the mesh head as initialised, and continues at step prn_steps with a fresh Adam.
  // hmr::InputError for an unreadable file, another body model or a PRN of another shape.
  void startFromPrn(const std::filesystem::path& path);
  TrainStep step();  // one optimiser step (of the stage the run is in)
  TrainValidation validate();
  void saveCheckpoint();
  void saveWeights(const std::filesystem::path& path) const;
  // Runs until the configured steps are done (or `max_steps` more steps, when >= 0), with
  // progress (done = step, stage "train prn" / "train e2e" / "train shape") and cancelling through
  // `control`; checkpoints on the way and at the end, weights (out/weights.pt) at the end of every
  // run.
  TrainSummary run(const Control& control = {}, int max_steps = -1,
                   const std::function<void(const TrainStep&)>& on_step = {});

  int stepsDone() const;
  int totalSteps() const;
  const TrainConfig& config() const;

 private:
  bool resumeLocal();
  TrainStep shapeStep();  // stage 3
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace hmr

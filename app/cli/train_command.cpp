// hmr train: trains the LiDAR-HMR network on person crops drawn from the generator on the fly.
#include <fmt/format.h>

#include <csignal>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "hmr/body/model_npz.h"
#include "hmr/core/random.h"
#include "hmr/io/json_file.h"
#include "hmr/net/distributed.h"
#include "hmr/net/lidar_hmr.h"
#include "hmr/net/trainer.h"
#include "hmr/sim/synth.h"

namespace hmr::cli {
namespace {

CancelToken g_cancel;
extern "C" void onInterrupt(int) {
  g_cancel.cancel();
}

// The sensor of a sample: a random one (random_sensors of the samples), else a built-in with
// perturbed beams, azimuth step, mount height and tilt; then ring-wise dropout.
SensorModel perturbedSensor(const std::vector<SensorModel>& sensors, const TrainDataConfig& d,
                            std::mt19937_64& rng) {
  SensorModel s;
  if (d.random_sensors > 0 && unitFromBits(rng()) < d.random_sensors) {
    s = randomSensor(rng);
  } else {
    s = sensors[rng() % sensors.size()];
    for (double& e : s.elevation_deg)
      e += uniformIn(rng, -d.perturb_beams_deg, d.perturb_beams_deg);
    s.azimuth_step_deg *= 1 + uniformIn(rng, -d.perturb_azimuth, d.perturb_azimuth);
    s.mount_height_m =
        std::max(0.3, s.mount_height_m + uniformIn(rng, -d.perturb_mount_m, d.perturb_mount_m));
    if (d.perturb_pitch_deg > 0)
      s.mount_pitch_deg += uniformIn(rng, -d.perturb_pitch_deg, d.perturb_pitch_deg);
    if (d.perturb_roll_deg > 0)
      s.mount_roll_deg += uniformIn(rng, -d.perturb_roll_deg, d.perturb_roll_deg);
  }
  if (d.max_ring_dropout > 0) dropBeams(s, uniformIn(rng, 0, d.max_ring_dropout), rng);
  return s;
}

struct DataContext {
  std::shared_ptr<const BodyModel> model;
  MotionLibrary motions;
  std::unique_ptr<PoseSampler> train_poses, val_poses;  // disjoint clips (ClipSplit)
  std::vector<SensorModel> sensors;
  TrainDataConfig data;
};

TrainSample drawSample(const DataContext& ctx, const PoseSampler& poses, std::uint64_t seed) {
  std::mt19937_64 rng(mixSeed(seed, 0x73656e));
  const SensorModel sensor = perturbedSensor(ctx.sensors, ctx.data, rng);
  PersonSynthOptions o;
  o.min_distance_m = ctx.data.min_distance_m;
  o.max_distance_m = ctx.data.max_distance_m;
  o.occluder_probability = ctx.data.occluder_probability;
  o.min_points = ctx.data.min_points;
  const PersonSample p = synthesizePerson(*ctx.model, poses, sensor, o, seed);
  TrainSample s;
  s.params = p.params;
  s.joints = p.joints;
  s.vertices = p.vertices;
  // Point dropout of 0 .. max_dropout (real scans return fewer points than the simulator).
  const double dropout = uniformIn(rng, 0, ctx.data.max_dropout);
  for (const auto& q : p.points) {
    if (unitFromBits(rng()) >= dropout) s.points.push_back(q);
  }
  if (s.points.empty() && !p.points.empty()) s.points.push_back(p.points.front());
  // Ground remnants in the crop box (the scene pipeline's crops keep some).
  if (unitFromBits(rng()) < ctx.data.ground_points && !s.points.empty()) {
    const Eigen::Vector3d lo = p.vertices.colwise().minCoeff().transpose().array() - 0.2;
    const Eigen::Vector3d hi = p.vertices.colwise().maxCoeff().transpose().array() + 0.2;
    const int n = static_cast<int>(uniformIn(rng, 0, 0.3) * static_cast<double>(s.points.size()));
    for (int i = 0; i < n; ++i)
      s.points.emplace_back(static_cast<float>(uniformIn(rng, lo.x(), hi.x())),
                            static_cast<float>(uniformIn(rng, lo.y(), hi.y())),
                            static_cast<float>(lo.z() + 0.2 + gaussian(rng, 0.02)));
  }
  return s;
}

}  // namespace

void addTrainCommand(CLI::App& app) {
  auto config_path = std::make_shared<std::filesystem::path>();
  auto out = std::make_shared<std::filesystem::path>();
  auto model_path = std::make_shared<std::filesystem::path>();
  auto motions_dir = std::make_shared<std::filesystem::path>();
  auto resume = std::make_shared<bool>(false);
  auto from_prn = std::make_shared<std::filesystem::path>();
  auto quiet = std::make_shared<bool>(false);
  auto max_steps = std::make_shared<int>(-1);
  auto threads = std::make_shared<int>(0);
  auto world = std::make_shared<int>(0), rank = std::make_shared<int>(-1);
  auto master_addr = std::make_shared<std::string>();
  auto master_port = std::make_shared<int>(0);
  auto timeout_s = std::make_shared<double>(0);
  CLI::App* cmd = app.add_subcommand(
      "train", "Train the LiDAR-HMR network (PRN, then end to end) on generated person crops");
  cmd->add_option("--config", *config_path, "Training config JSON (see resources/train_small.json)")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--out", *out,
                  "Run folder: checkpoint.pt, train.log, weights.pt "
                  "(default: train_<config name>)");
  cmd->add_flag("--resume", *resume, "Continue from the run folder's checkpoint");
  cmd->add_option("--from-prn", *from_prn,
                  "Skip stage 1: take the PRN of this checkpoint or weights file and train the "
                  "mesh head end to end (ablations of the mesh head on one PRN)")
      ->check(CLI::ExistingFile)
      ->excludes("--resume");
  cmd->add_option("--model", *model_path, "SMPL-layout .npz (default: the built OpenBody model)");
  cmd->add_option("--motions", *motions_dir,
                  "Folder of BVH clips (default: the shared CMU and MakeHuman clips)");
  cmd->add_option("--max-steps", *max_steps, "Stop after this many steps (the run can be resumed)");
  cmd->add_flag("--quiet", *quiet, "No progress bar");
  cmd->add_option("--threads", *threads,
                  "Threads of this process (default: the config's; may "
                  "change on --resume)")
      ->check(CLI::Range(1, 256));
  const std::string dist = "Data-parallel (docs/engine.md): ";
  cmd->add_option("--world-size", *world,
                  dist +
                      "number of processes (default: torchrun's WORLD_SIZE, srun's "
                      "SLURM_STEP_NUM_TASKS, else 1)")
      ->check(CLI::Range(1, 1 << 20));
  cmd->add_option("--rank", *rank,
                  dist +
                      "this process's rank, 0 .. world size - 1 (default: "
                      "RANK, SLURM_PROCID)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--master-addr", *master_addr,
                  dist + "rank 0's host (default: MASTER_ADDR, the job's first node, 127.0.0.1)");
  cmd->add_option("--master-port", *master_port,
                  dist +
                      "rank 0's rendezvous port (default: MASTER_PORT, 29500 + job id % 1000 "
                      "under Slurm, 29500)")
      ->check(CLI::Range(1, 65535));
  cmd->add_option("--dist-timeout", *timeout_s,
                  dist + "seconds before a rendezvous or collective fails (default 300)")
      ->check(CLI::PositiveNumber);
  cmd->callback([=] {
    TrainConfig cfg = trainConfigFromJson(readJsonFile(*config_path), config_path->string());
    if (*threads > 0) cfg.threads = *threads;
    DistributedConfig distributed = distributedFromEnvironment();
    if (*world > 0 || *rank >= 0) {
      if (*world == 0 || *rank < 0) throw InputError("--world-size and --rank go together");
      distributed.world_size = *world;
      distributed.rank = *rank;
      distributed.launcher = "flags";
    }
    if (!master_addr->empty()) distributed.master_addr = *master_addr;
    if (*master_port > 0) distributed.master_port = *master_port;
    if (*timeout_s > 0) distributed.timeout_s = *timeout_s;
    requireValidOptions(distributed.Check(), {{"rank", "--rank"},
                                              {"world_size", "--world-size"},
                                              {"master_port", "--master-port"},
                                              {"master_addr", "--master-addr"},
                                              {"timeout_s", "--dist-timeout"}});
    const bool root = distributed.rank == 0;
    const bool show = root && !*quiet;
    const std::filesystem::path dir =
        out->empty() ? std::filesystem::path("train_" + config_path->stem().string()) : *out;
    if (!*resume && std::filesystem::exists(dir / "checkpoint.pt"))
      throw InputError(
          fmt::format("{} holds a checkpoint: pass --resume to continue it, or "
                      "choose another --out",
                      dir.string()));
    auto ctx = std::make_shared<DataContext>();
    ctx->model = std::make_shared<const BodyModel>(loadBodyModel(resolveModelPath(*model_path)));
    ctx->data = cfg.data;
    for (const std::string& s : cfg.data.sensors) ctx->sensors.push_back(loadSensor(s));
    ctx->motions = loadMotionsOrProcedural(*motions_dir, *ctx->model, !show);
    // Validation draws from the val split (hmr/sim/pose_sampler.h), training from the train split;
    // the test split is left for `hmr eval`.
    PoseSamplerOptions train_poses, val_poses;
    const bool fifth = cfg.data.split == "index-fifth";
    train_poses.clips = fifth ? ClipSplit::kFifthTrain : ClipSplit::kTrain;
    val_poses.clips = fifth ? ClipSplit::kFifthHeldOut : ClipSplit::kVal;
    ctx->train_poses =
        std::make_unique<PoseSampler>(&ctx->motions, ctx->model->numBetas(), train_poses);
    ctx->val_poses =
        std::make_unique<PoseSampler>(&ctx->motions, ctx->model->numBetas(), val_poses);
    const std::uint64_t train_seed = mixSeed(cfg.seed, 0x747261696e);
    const std::uint64_t val_seed = mixSeed(cfg.seed, 0x76616c);
    Trainer trainer(
        ctx->model, cfg, dir,
        [ctx, train_seed](std::uint64_t i) {
          return drawSample(*ctx, *ctx->train_poses, mixSeed(train_seed, i));
        },
        [ctx, val_seed](std::uint64_t i) {
          return drawSample(*ctx, *ctx->val_poses, mixSeed(val_seed, i));
        },
        distributed);
    if (*resume && !trainer.resume())
      throw InputError(fmt::format("--resume: {} holds no checkpoint.pt", dir.string()));
    if (!from_prn->empty()) trainer.startFromPrn(*from_prn);
    if (root) {
      const LidarHmrNet probe(ctx->model, cfg.net, cfg.seed);
      const auto f = probe.flopsPerPerson();
      fmt::print(
          "network: {} parameters, {:.2f} GFLOPs per person (PRN {:.2f}, MRN {:.2f}, "
          "MeshIK {:.3f}); body model {} (hash {})\n",
          probe.numParameters(), f.total() / 1e9, f.prn / 1e9, f.mrn / 1e9, f.mesh_ik / 1e9,
          ctx->model->data().name, bodyModelHash(*ctx->model));
      fmt::print("BLAS: {}\n", LidarHmrNet::blasLibrary());
      fmt::print(
          "training: {} PRN steps (batch {}), {} end-to-end steps (batch {}), {} shape "
          "head steps (batch {}), {} threads; from step {}; run folder {}\n",
          cfg.prn_steps, cfg.prn_batch, cfg.e2e_steps, cfg.e2e_batch, cfg.shape_steps,
          cfg.shape_batch, cfg.threads, trainer.stepsDone(), dir.string());
      if (distributed.world_size > 1)
        fmt::print(
            "data-parallel: {} ranks ({}), rendezvous {}:{}; each draws 1/{} of every "
            "batch, one allreduce of {} gradients ({:.1f} MB) a step\n",
            distributed.world_size, distributed.launcher, distributed.master_addr,
            distributed.master_port, distributed.world_size, probe.numParameters(),
            4e-6 * static_cast<double>(probe.numParameters()));
    }
    std::signal(SIGINT, onInterrupt);
    std::signal(SIGTERM, onInterrupt);
    Executor pool(cfg.threads);
    ProgressBar bar(show);
    double running = -1;
    std::string text;
    const TrainSummary s =
        trainer.run(Control(&pool, &g_cancel,
                            [&](const Progress& p) {
                              bar.update(p);
                              if (show) std::fprintf(stderr, "%s", text.c_str());
                              return true;
                            }),
                    *max_steps, [&](const TrainStep& st) {
                      if (st.stage == "shape" &&
                          st.step == trainer.config().prn_steps + trainer.config().e2e_steps + 1)
                        running = -1;  // another loss from here on
                      running = running < 0 ? st.loss : 0.95 * running + 0.05 * st.loss;
                      if (st.stage == "shape") {
                        text = fmt::format(" rest shape: loss {:.4f}   ", running);
                        return;
                      }
                      const auto term = [&](const char* k) {
                        const auto it = st.terms.find(k);
                        return it == st.terms.end() ? 0.0 : it->second;
                      };
                      text = fmt::format(
                          " loss {:.4f} (joints {:.3f} m, seg {:.3f}{})   ", running,
                          term("joints"), term("seg"),
                          st.stage == "e2e" ? fmt::format(", vertices {:.3f} m, ik {:.3f} m",
                                                          term("mrn_vertices"), term("ik_vertices"))
                                            : std::string());
                    });
    bar.finish();
    std::signal(SIGINT, SIG_DFL);
    std::signal(SIGTERM, SIG_DFL);
    if (!root) return;  // rank 0 reports for all
    double samples = 0;
    for (const TrainStep& st : s.log)
      samples += st.stage == "prn"   ? cfg.prn_batch
                 : st.stage == "e2e" ? cfg.e2e_batch
                                     : cfg.shape_batch;
    fmt::print(
        "{} steps in {:.1f} s ({:.2f} s/step, {:.1f} samples/s over {} rank{}), now at step "
        "{}/{}{}\n",
        s.steps, s.seconds, s.seconds / std::max(1, s.steps), samples / std::max(1e-9, s.seconds),
        distributed.world_size, distributed.world_size > 1 ? "s" : "", trainer.stepsDone(),
        trainer.totalSteps(),
        s.termination == Termination::kCancelled ? " (stopped; --resume continues)" : "");
    if (!s.log.empty())
      fmt::print("loss: first {:.4f}, last {:.4f} (log: {})\n", s.log.front().loss,
                 s.log.back().loss, (dir / "train.log").string());
    for (const TrainValidation& v : s.validations)
      fmt::print("validation at step {}: PRN MPJPE {:.2f} cm{}{}\n", v.step, v.prn_mpjpe_cm,
                 v.mrn_mpvpe_cm > 0 ? fmt::format(", MRN MPVPE {:.2f} cm, MeshIK MPVPE {:.2f} cm",
                                                  v.mrn_mpvpe_cm, v.ik_mpvpe_cm)
                                    : std::string(),
                 v.shape_rest_zero_cm > 0
                     ? fmt::format(", shape head rest error {:.2f} cm, edges {:.3f} (mean shape "
                                   "{:.2f} cm, {:.3f})",
                                   v.shape_rest_cm, v.shape_rest_mpere, v.shape_rest_zero_cm,
                                   v.shape_rest_zero_mpere)
                     : std::string());
    fmt::print("weights{}: {}\n",
               trainer.stepsDone() >= trainer.totalSteps()
                   ? std::string()
                   : fmt::format(" (step {} of {})", trainer.stepsDone(), trainer.totalSteps()),
               (dir / "weights.pt").string());
  });
}

}  // namespace hmr::cli

// Training: PRN pretraining, then end to end; checkpoints and exact resume.
#include "hmr/net/trainer.h"

#include <fmt/format.h>

#include <chrono>
#include <fstream>
#include <nlohmann/json.hpp>

#include "collective.h"
#include "hmr/core/atomic_file.h"
#include "hmr/core/error.h"
#include "hmr/core/log.h"
#include "hmr/core/random.h"
#include "network.h"

namespace hmr {
namespace {

using Clock = std::chrono::steady_clock;
constexpr const char* kCheckpointFormat = "hmr-lidar-hmr-checkpoint/1";

// The parts of a config that a resumed run must share with the checkpoint's.
nlohmann::json resumeKey(const TrainConfig& c) {
  nlohmann::json j = toJson(c);
  for (const char* k : {"prn_steps", "e2e_steps", "shape_steps", "checkpoint_steps",
                        "checkpoint_minutes", "log_steps", "val_steps", "val_samples", "threads"})
    j.erase(k);
  // Inference's polish and flip-test settings: training uses neither.
  for (const char* k : {"ik_polish_iterations", "ik_vertex_sigma_m", "ik_joint_sigma_m",
                        "ik_shape_weight", "ik_pose_weight", "ik_prior_shape_weight", "flip_test"})
    j["net"].erase(k);
  return j;
}

// The same without stage 3's settings: a run made without the shape head may go on with one
// (before stage 3 nothing reads them).
nlohmann::json withoutShapeStage(nlohmann::json j) {
  j.erase("shape_batch");
  j.erase("shape_lr");
  j["net"].erase("shape_head");
  return j;
}

}  // namespace

struct Trainer::Impl {
  TrainConfig cfg;
  std::filesystem::path out;
  SampleSource train, val;
  std::unique_ptr<LidarHmrNet> net;
  std::unique_ptr<torch::optim::Adam> adam;
  std::unique_ptr<torch::optim::Adam> shape_adam;  // stage 3's, over the shape head only
  int step = 0;
  std::uint64_t samples = 0;
  Clock::time_point last_checkpoint = Clock::now();
  std::vector<std::pair<std::uint64_t, std::vector<TrainSample>>> val_cache;  // this rank's chunks
  Executor* pool = nullptr;
  std::unique_ptr<net::Collective> comm;

  LidarHmrNet::Impl& m() const { return net->impl(); }

  // `offset`: the first sample's place in the whole batch (its resampling seed).
  net::Targets batch(const std::vector<TrainSample>& s, std::uint64_t salt,
                     std::uint64_t offset = 0) const {
    const auto b = static_cast<int64_t>(s.size());
    const int64_t n = cfg.net.num_points, v = m().body.num_vertices;
    net::Targets t;
    t.points = torch::zeros({b, n, 3});
    t.joints15 = torch::zeros({b, kNetJoints, 3});
    t.joints24 = torch::zeros({b, kNumJoints, 3});
    t.vertices = torch::zeros({b, v, 3});
    const int64_t nb = m().body.num_betas;
    t.betas = torch::zeros({b, nb});
    auto ba = t.betas.accessor<float, 2>();
    auto pa = t.points.accessor<float, 3>();
    auto j15 = t.joints15.accessor<float, 3>();
    auto j24 = t.joints24.accessor<float, 3>();
    auto va = t.vertices.accessor<float, 3>();
    for (int64_t i = 0; i < b; ++i) {
      const TrainSample& x = s[static_cast<std::size_t>(i)];
      std::vector<Eigen::Vector3f> pts = x.points;
      if (pts.empty()) pts.push_back(x.joints.row(0).transpose().cast<float>());
      const net::CropFrame frame = net::cropFrame(pts);
      const std::vector<int> idx =
          resampleIndices(pts.size(), static_cast<std::size_t>(n),
                          mixSeed(salt, offset + static_cast<std::uint64_t>(i)));
      for (int64_t j = 0; j < n; ++j) {
        const Eigen::Vector3f p =
            frame.toNet(pts[static_cast<std::size_t>(idx[static_cast<std::size_t>(j)])]);
        for (int k = 0; k < 3; ++k) pa[i][j][k] = p[k];
      }
      for (int k = 0; k < kNumJoints; ++k) {
        const Eigen::Vector3d q = frame.toNet(Eigen::Vector3d(x.joints.row(k).transpose()));
        for (int d = 0; d < 3; ++d) j24[i][k][d] = static_cast<float>(q[d]);
      }
      for (int k = 0; k < kNetJoints; ++k) {
        const Eigen::Vector3d q = frame.toNet(
            Eigen::Vector3d(x.joints.row(kEvalJoints[static_cast<std::size_t>(k)]).transpose()));
        for (int d = 0; d < 3; ++d) j15[i][k][d] = static_cast<float>(q[d]);
      }
      check(x.vertices.rows() == v, "training sample without the model's vertices");
      for (int k = 0; k < nb; ++k)
        ba[i][k] = k < x.params.betas.size() ? static_cast<float>(x.params.betas[k]) : 0.0f;
      for (int64_t r = 0; r < v; ++r) {
        const Eigen::Vector3d q = frame.toNet(Eigen::Vector3d(x.vertices.row(r).transpose()));
        for (int d = 0; d < 3; ++d) va[i][r][d] = static_cast<float>(q[d]);
      }
    }
    return t;
  }

  std::vector<TrainSample> draw(const SampleSource& source, std::uint64_t first, int count) const {
    std::vector<TrainSample> s(static_cast<std::size_t>(count));
    executorOr(pool).parallelFor(s.size(), [&](std::size_t i) { s[i] = source(first + i); });
    return s;
  }

  bool e2e() const { return step >= cfg.prn_steps; }
  bool shapeStage() const { return step >= cfg.prn_steps + cfg.e2e_steps; }
  std::string stage() const { return shapeStage() ? "shape" : e2e() ? "e2e" : "prn"; }

  // lr_halve_at applies to each stage in turn (fractions of its steps).
  double learningRate() const {
    const auto progress_in = [this](int first, int steps) {
      return steps > 0 ? static_cast<double>(step - first) / steps : 0.0;
    };
    double lr = cfg.lr, progress = progress_in(0, cfg.prn_steps);
    if (shapeStage()) {
      lr = cfg.shape_lr;
      progress = progress_in(cfg.prn_steps + cfg.e2e_steps, cfg.shape_steps);
    } else if (e2e()) {
      lr = cfg.e2e_lr;
      progress = progress_in(cfg.prn_steps, cfg.e2e_steps);
    }
    for (const double at : cfg.lr_halve_at) {
      if (progress >= at) lr *= 0.5;
    }
    return lr;
  }

  // This rank's part of a batch of `b`: samples [first, first + count) of it.
  std::pair<int, int> share(int b) const {
    const int first = b * comm->rank() / comm->size(), last = b * (comm->rank() + 1) / comm->size();
    return {first, last - first};
  }
  // This rank's part of the next `b` training samples as a batch.
  net::Targets nextBatch(int b) const {
    const auto [first, count] = share(b);
    return batch(draw(train, samples + static_cast<std::uint64_t>(first), count),
                 mixSeed(cfg.seed, 0x7265736d + samples), static_cast<std::uint64_t>(first));
  }
  net::BatchShare lossShare(int b) const {
    net::BatchShare s;
    if (comm->size() == 1) return s;
    s.fraction = static_cast<double>(share(b).second) / b;
    s.total = [this](const torch::Tensor& x) {
      std::vector<torch::Tensor> v = {x.clone()};
      comm->sum(v, "a loss normaliser");
      return v[0];
    };
    return s;
  }
  // The whole batch's loss and terms from every rank's share (the same on every rank).
  void reduceLog(TrainStep& log) const {
    if (comm->size() == 1) return;
    std::vector<double> values = {log.loss};
    for (const auto& [k, v] : log.terms) values.push_back(v);
    std::vector<torch::Tensor> t = {torch::tensor(values, torch::kDouble)};
    comm->sum(t, "the loss");
    log.loss = t[0][0].item<double>();
    std::size_t i = 1;
    for (auto& [k, v] : log.terms) v = t[0][static_cast<int64_t>(i++)].item<double>();
  }
  // Sums the gradients over the ranks (each rank's loss is its share: the sum is the batch's).
  void reduceGradients(const std::vector<torch::Tensor>& parameters) const {
    if (comm->size() == 1) return;
    std::vector<torch::Tensor> grads;
    for (const auto& p : parameters) {
      if (p.grad().defined()) grads.push_back(p.grad());
    }
    comm->sum(grads, "the gradient allreduce");
  }
  std::vector<torch::Tensor> weights() const {
    std::vector<torch::Tensor> w = m().module->parameters();
    if (m().shape_head) {
      for (const auto& p : m().shape_head->parameters()) w.push_back(p);
    }
    return w;
  }
  // Every rank must hold the same weights (they start alike and apply the same averaged
  // gradient); with more than one rank, rank 0 logs every rank's checksum.
  void checkReplicas() const {
    if (comm->size() == 1) return;
    const std::vector<std::int64_t> sums =
        comm->gather(net::checksum(weights()), "the weights check");
    if (comm->root()) appendLog({{"replicas_at_step", step}, {"weights_checksums", sums}});
    for (std::size_t r = 1; r < sums.size(); ++r) {
      if (sums[r] != sums[0])
        throw InvariantError(
            fmt::format("distributed training: rank {} holds other weights than "
                        "rank 0 at step {}",
                        r, step));
    }
  }
  void setRate(torch::optim::Adam& optimizer) const {
    for (auto& group : optimizer.param_groups())
      static_cast<torch::optim::AdamOptions&>(group.options()).lr(learningRate());
  }

  void finishStep(TrainStep& log, int batch, Clock::time_point start) {
    samples += static_cast<std::uint64_t>(batch);
    log.step = ++step;
    log.seconds = std::chrono::duration<double>(Clock::now() - start).count();
    if (log.step % cfg.log_steps == 0) {
      nlohmann::json line = {{"step", log.step},
                             {"stage", log.stage},
                             {"loss", log.loss},
                             {"lr", learningRate()},
                             {"seconds", log.seconds}};
      for (const auto& [k, v] : log.terms) line["terms"][k] = v;
      appendLog(line);
    }
  }

  void appendLog(const nlohmann::json& line) const {
    if (!comm->root()) return;
    std::ofstream f(out / "train.log", std::ios::app);
    f << line.dump() << '\n';
  }
};

Trainer::Trainer(std::shared_ptr<const BodyModel> model, TrainConfig config,
                 std::filesystem::path out_dir, SampleSource train, SampleSource val,
                 const DistributedConfig& distributed)
    : impl_(std::make_unique<Impl>()) {
  requireValid(config.Check(), "training config");
  requireValid(distributed.Check(), "distributed training");
  for (const auto& [name, b] : {std::pair{"prn_batch", config.prn_batch},
                                {"e2e_batch", config.e2e_batch},
                                {"shape_batch", config.shape_batch}}) {
    if (b < distributed.world_size)
      throw InputError(
          fmt::format("training config: {} ({}) is smaller than the world size ({}): "
                      "every rank needs at least one sample of each batch",
                      name, b, distributed.world_size));
  }
  Impl& t = *impl_;
  t.cfg = std::move(config);
  t.out = std::move(out_dir);
  t.train = std::move(train);
  t.val = std::move(val);
  at::set_num_threads(t.cfg.threads);
  t.net = std::make_unique<LidarHmrNet>(std::move(model), t.cfg.net, t.cfg.seed);
  t.adam = std::make_unique<torch::optim::Adam>(t.m().module->parameters(),
                                                torch::optim::AdamOptions(t.cfg.lr));
  if (t.m().shape_head)
    t.shape_adam = std::make_unique<torch::optim::Adam>(t.m().shape_head->parameters(),
                                                        torch::optim::AdamOptions(t.cfg.shape_lr));
  createDirectories(t.out);
  t.comm = std::make_unique<net::Collective>(distributed);
  t.checkReplicas();
}

Trainer::Trainer(Trainer&&) noexcept = default;
Trainer& Trainer::operator=(Trainer&&) noexcept = default;
Trainer::~Trainer() = default;

int Trainer::stepsDone() const {
  return impl_->step;
}
int Trainer::totalSteps() const {
  return impl_->cfg.prn_steps + impl_->cfg.e2e_steps + impl_->cfg.shape_steps;
}
const TrainConfig& Trainer::config() const {
  return impl_->cfg;
}

TrainStep Trainer::step() {
  Impl& t = *impl_;
  if (t.shapeStage()) return shapeStep();
  const auto start = Clock::now();
  const bool e2e = t.e2e();
  const int b = e2e ? t.cfg.e2e_batch : t.cfg.prn_batch;
  const net::Targets target = t.nextBatch(b);
  t.setRate(*t.adam);
  auto& module = t.m().module;
  module->train();
  t.adam->zero_grad();
  TrainStep log;
  log.stage = e2e ? "e2e" : "prn";
  const net::BatchShare share = t.lossShare(b);
  const net::PrnOutput prn = module->prn(target.points);
  torch::Tensor loss = net::prnLoss(prn, target, log.terms, share);
  if (e2e) {
    // The mesh head sees the PRN's outputs with their gradient scaled by e2e_prn_gradient.
    // Gradual unfreezing: over the first e2e_prn_gradient_ramp of stage 2 the share grows from 0.
    const double ramp = t.cfg.e2e_prn_gradient_ramp * t.cfg.e2e_steps;
    const double g = t.cfg.e2e_prn_gradient *
                     (ramp > 0 ? std::clamp((t.step - t.cfg.prn_steps) / ramp, 0.0, 1.0) : 1.0);
    const auto scaled = [g](const torch::Tensor& x) {
      return g >= 1 ? x : g <= 0 ? x.detach() : x.detach() + g * (x - x.detach());
    };
    net::PrnOutput to_mesh = prn;
    to_mesh.features = scaled(prn.features);
    to_mesh.joints = scaled(prn.joints);
    to_mesh.point_tokens = scaled(prn.point_tokens);
    const net::MrnOutput mrn = module->mrn(to_mesh);
    const net::IkOutput ik = net::meshIk(t.m().body, mrn.levels[0], net::ikSettings(t.cfg.net));
    loss = loss + net::meshLoss(t.m().body, mrn, ik, target, log.terms, share);
  }
  log.loss = loss.item<double>();
  t.reduceLog(log);
  bool finite = std::isfinite(log.loss);
  if (finite) {
    loss.backward();
    t.reduceGradients(module->parameters());
    for (const auto& p : module->parameters()) {
      if (p.grad().defined() && !torch::isfinite(p.grad()).all().item<bool>()) {
        finite = false;
        break;
      }
    }
  }
  if (finite) {
    torch::nn::utils::clip_grad_norm_(module->parameters(), 10.0);
    t.adam->step();
  } else {
    log.terms["skipped"] = 1;  // a non-finite loss or gradient (e.g. a degenerate SVD)
    logger().warn("train step {}: non-finite loss or gradient, step skipped", t.step + 1);
  }
  t.finishStep(log, b, start);
  return log;
}

// Stage 3: the shape head on the frozen PRN and MRN (as inference runs them: eval mode).
TrainStep Trainer::shapeStep() {
  Impl& t = *impl_;
  const auto start = Clock::now();
  const int b = t.cfg.shape_batch;
  const net::Targets target = t.nextBatch(b);
  t.setRate(*t.shape_adam);
  auto& module = t.m().module;
  module->eval();
  net::PrnOutput prn;
  net::MrnOutput mrn;
  {
    torch::NoGradGuard guard;
    prn = module->prn(target.points);
    mrn = module->mrn(prn);
  }
  t.m().shape_head->train();
  t.shape_adam->zero_grad();
  TrainStep log;
  log.stage = "shape";
  // The rest-pose vertex error (m) plus MPERE's shape part: the first is dominated by the betas
  // that move vertices far (stature), the second by those that change edge lengths (girth).
  const torch::Tensor betas = t.m().shape_head->forward(prn, mrn);
  const net::BatchShare share = t.lossShare(b);
  torch::Tensor vertices = net::restShapeError(t.m().body, betas, target.betas),
                edges = net::restShapeEdgeError(t.m().body, betas, target.betas);
  if (share.fraction != 1) {
    vertices = vertices * share.fraction;
    edges = edges * share.fraction;
  }
  const torch::Tensor loss = vertices + edges;
  log.loss = loss.item<double>();
  log.terms["rest_vertices"] = vertices.item<double>();
  log.terms["rest_edges"] = edges.item<double>();
  t.reduceLog(log);
  if (std::isfinite(log.loss)) {
    loss.backward();
    t.reduceGradients(t.m().shape_head->parameters());
    torch::nn::utils::clip_grad_norm_(t.m().shape_head->parameters(), 10.0);
    t.shape_adam->step();
  } else {
    log.terms["skipped"] = 1;
    logger().warn("train step {}: non-finite loss, step skipped", t.step + 1);
  }
  t.finishStep(log, b, start);
  return log;
}

TrainValidation Trainer::validate() {
  Impl& t = *impl_;
  const std::size_t chunk = static_cast<std::size_t>(t.cfg.e2e_batch);
  const std::size_t total = static_cast<std::size_t>(std::max(0, t.cfg.val_samples));
  // The validation samples in chunks of e2e_batch; chunk k is rank k % world size's.
  if (t.val_cache.empty()) {
    for (std::size_t first = chunk * static_cast<std::size_t>(t.comm->rank()); first < total;
         first += chunk * static_cast<std::size_t>(t.comm->size()))
      t.val_cache.emplace_back(
          first, t.draw(t.val, first, static_cast<int>(std::min(chunk, total - first))));
  }
  TrainValidation v;
  v.step = t.step;
  if (total == 0) return v;
  torch::NoGradGuard guard;
  auto& module = t.m().module;
  module->eval();
  const bool e2e = t.e2e();
  double je = 0, ve = 0, ie = 0, se = 0, s0 = 0, ee = 0, e0 = 0;
  for (const auto& [first, part] : t.val_cache) {
    const net::Targets target = t.batch(part, mixSeed(t.cfg.seed, 0x76616c + first));
    const net::PrnOutput prn = module->prn(target.points);
    je += (prn.joints - target.joints15).norm(2, -1).mean(1).sum().item<double>();
    if (e2e) {
      const net::MrnOutput mrn = module->mrn(prn);
      const net::IkOutput ik = net::meshIk(t.m().body, mrn.levels[0], net::ikSettings(t.cfg.net));
      ve += (mrn.levels[0] - target.vertices).norm(2, -1).mean(1).sum().item<double>();
      ie += (ik.vertices - target.vertices).norm(2, -1).mean(1).sum().item<double>();
      if (t.m().shape_head) {
        const double k = static_cast<double>(part.size());
        t.m().shape_head->eval();
        const torch::Tensor betas = t.m().shape_head->forward(prn, mrn),
                            zero = torch::zeros_like(target.betas);
        se += k * net::restShapeError(t.m().body, betas, target.betas).item<double>();
        s0 += k * net::restShapeError(t.m().body, zero, target.betas).item<double>();
        ee += k * net::restShapeEdgeError(t.m().body, betas, target.betas).item<double>();
        e0 += k * net::restShapeEdgeError(t.m().body, zero, target.betas).item<double>();
      }
    }
  }
  if (t.comm->size() > 1) {
    std::vector<torch::Tensor> sums = {
        torch::tensor(std::vector<double>{je, ve, ie, se, s0, ee, e0}, torch::kDouble)};
    t.comm->sum(sums, "the validation");
    const auto at = [&](int64_t i) { return sums[0][i].item<double>(); };
    je = at(0), ve = at(1), ie = at(2), se = at(3), s0 = at(4), ee = at(5), e0 = at(6);
  }
  const double n = static_cast<double>(total);
  v.prn_mpjpe_cm = 100 * je / n;
  v.mrn_mpvpe_cm = 100 * ve / n;
  v.ik_mpvpe_cm = 100 * ie / n;
  v.shape_rest_cm = 100 * se / n;
  v.shape_rest_zero_cm = 100 * s0 / n;
  v.shape_rest_mpere = ee / n;
  v.shape_rest_zero_mpere = e0 / n;
  nlohmann::json line = {{"validation", v.step}, {"prn_mpjpe_cm", v.prn_mpjpe_cm}};
  if (e2e) {
    line["mrn_mpvpe_cm"] = v.mrn_mpvpe_cm;
    line["ik_mpvpe_cm"] = v.ik_mpvpe_cm;
    if (t.m().shape_head) {
      line["shape_rest_cm"] = v.shape_rest_cm;
      line["shape_rest_zero_cm"] = v.shape_rest_zero_cm;
      line["shape_rest_mpere"] = v.shape_rest_mpere;
      line["shape_rest_zero_mpere"] = v.shape_rest_zero_mpere;
    }
  }
  t.appendLog(line);
  return v;
}

void Trainer::saveCheckpoint() {
  Impl& t = *impl_;
  t.last_checkpoint = Clock::now();
  if (!t.comm->root()) return;  // rank 0 writes for all (they hold the same state)
  writeFileAtomically(t.out / "checkpoint.pt", [&](const std::filesystem::path& temp) {
    torch::serialize::OutputArchive archive, weights, optim;
    archive.write("format", c10::IValue(std::string(kCheckpointFormat)));
    archive.write("train_config", c10::IValue(resumeKey(t.cfg).dump()));
    archive.write("step", c10::IValue(static_cast<int64_t>(t.step)));
    archive.write("samples", c10::IValue(static_cast<int64_t>(t.samples)));
    net::writeModule(weights, t.m().module, t.m().shape_head, t.cfg.net, t.m().model_hash);
    archive.write("weights", weights);
    t.adam->save(optim);
    archive.write("optimizer", optim);
    if (t.shape_adam) {
      torch::serialize::OutputArchive shape_optim;
      t.shape_adam->save(shape_optim);
      archive.write("shape_optimizer", shape_optim);
    }
    archive.save_to(temp.string());
  });
  t.last_checkpoint = Clock::now();
}

bool Trainer::resume() {
  Impl& t = *impl_;
  // Every rank reads the checkpoint (the run folder is shared) and they compare what they
  // found, so that a rank that cannot read it stops all of them instead of leaving them to
  // time out.
  int found = -2;  // -2: failed, -1: no checkpoint, else the step resumed at
  std::exception_ptr failure;
  try {
    found = resumeLocal() ? t.step : -1;
  } catch (const std::exception&) {
    failure = std::current_exception();
  }
  const std::vector<std::int64_t> all = t.comm->gather(found, "the resume check");
  if (failure) std::rethrow_exception(failure);
  for (std::size_t r = 0; r < all.size(); ++r) {
    if (all[r] == found) continue;
    throw IoError(fmt::format(
        "distributed training: rank {} {} {} but rank {} {}: every rank must see the same run "
        "folder (a shared file system)",
        r,
        all[r] == -2   ? "could not read"
        : all[r] == -1 ? "found no checkpoint in"
                       : "resumed",
        (t.out / "checkpoint.pt").string(), t.comm->rank(),
        found == -1 ? "found none" : fmt::format("resumed at step {}", found)));
  }
  if (found >= 0) t.checkReplicas();
  return found >= 0;
}

bool Trainer::resumeLocal() {
  Impl& t = *impl_;
  const std::filesystem::path path = t.out / "checkpoint.pt";
  if (!std::filesystem::exists(path)) return false;
  const std::string what = path.string();
  torch::serialize::InputArchive archive;
  try {
    archive.load_from(what);
  } catch (const c10::Error&) {
    throw InputError(fmt::format("{}: not a readable checkpoint", what));
  }
  c10::IValue format, key, step, samples;
  if (!archive.try_read("format", format) || !format.isString() ||
      format.toStringRef() != kCheckpointFormat || !archive.try_read("train_config", key) ||
      !archive.try_read("step", step) || !archive.try_read("samples", samples))
    throw InputError(fmt::format("{}: not a LiDAR-HMR training checkpoint", what));
  // Compared as configs, so that a checkpoint of a build that lacked a key with its default
  // value resumes.
  nlohmann::json saved;
  try {
    saved = resumeKey(trainConfigFromJson(nlohmann::json::parse(key.toStringRef()), what));
  } catch (const std::exception&) {
    saved = nullptr;
  }
  torch::serialize::InputArchive weights, optim, head, shape_optim;
  archive.read("weights", weights);
  const NetConfig saved_net = net::readWeightsHeader(weights, t.m().model_hash, what);
  // A run without the shape head may take one on before stage 3 (the head starts as
  // initialised; a fresh run with the head makes the same first two stages).
  const bool adds_head = !saved_net.shape_head && t.cfg.net.shape_head &&
                         step.toInt() <= t.cfg.prn_steps + t.cfg.e2e_steps && saved.is_object() &&
                         withoutShapeStage(saved) == withoutShapeStage(resumeKey(t.cfg));
  if (saved != resumeKey(t.cfg) && !adds_head)
    throw InputError(fmt::format(
        "{}: the checkpoint was made with another training config (only the step counts, "
        "checkpoint, log, validation and thread settings and inference's (net "
        "ik_polish_iterations, ik_vertex_sigma_m, ik_joint_sigma_m, ik_shape_weight, "
        "ik_pose_weight, ik_prior_shape_weight, flip_test) may change on --resume, and a shape "
        "head may join before stage 3)",
        what));
  try {
    torch::serialize::InputArchive sub;
    weights.read("model", sub);
    t.m().module->load(sub);
    archive.read("optimizer", optim);
    t.adam->load(optim);
    if (t.m().shape_head && !adds_head) {
      weights.read("shape_head", head);
      t.m().shape_head->load(head);
      archive.read("shape_optimizer", shape_optim);
      t.shape_adam->load(shape_optim);
    }
  } catch (const c10::Error& e) {
    throw InputError(fmt::format("{}: checkpoint does not match the network: {}", what,
                                 e.what_without_backtrace()));
  }
  t.step = static_cast<int>(step.toInt());
  t.samples = static_cast<std::uint64_t>(samples.toInt());
  nlohmann::json line = {{"resumed", t.step}};
  if (adds_head) line["shape_head_added"] = true;
  t.appendLog(line);
  return true;
}

void Trainer::startFromPrn(const std::filesystem::path& path) {
  Impl& t = *impl_;
  const std::string what = path.string();
  torch::serialize::InputArchive archive, weights, sub;
  try {
    archive.load_from(what);
  } catch (const c10::Error&) {
    throw InputError(fmt::format("{}: not a readable checkpoint or weights file", what));
  }
  torch::serialize::InputArchive& source = archive.try_read("weights", weights) ? weights : archive;
  const NetConfig config = net::readWeightsHeader(source, t.m().model_hash, what);
  net::LidarHmrModule donor(config, t.m().body);
  try {
    source.read("model", sub);
    donor->load(sub);
  } catch (const c10::Error& e) {
    throw InputError(fmt::format("{}: unreadable network: {}", what, e.what_without_backtrace()));
  }
  const auto from = donor->named_parameters();
  int copied = 0;
  torch::NoGradGuard guard;
  for (auto& p : t.m().module->named_parameters()) {
    if (net::isMeshHeadParameter(p.key())) continue;
    const torch::Tensor* q = from.find(p.key());
    if (q == nullptr || !q->sizes().equals(p.value().sizes()))
      throw InputError(
          fmt::format("{}: its PRN has no parameter '{}' of the shape this config "
                      "needs",
                      what, p.key()));
    p.value().copy_(*q);
    ++copied;
  }
  t.step = t.cfg.prn_steps;
  t.samples =
      static_cast<std::uint64_t>(t.cfg.prn_steps) * static_cast<std::uint64_t>(t.cfg.prn_batch);
  t.appendLog({{"from_prn", what}, {"parameters", copied}});
}

void Trainer::saveWeights(const std::filesystem::path& path) const {
  impl_->net->save(path);
}

TrainSummary Trainer::run(const Control& control, int max_steps,
                          const std::function<void(const TrainStep&)>& on_step) {
  Impl& t = *impl_;
  t.pool = control.executor;
  const auto start = Clock::now();
  TrainSummary summary;
  const int total = totalSteps();
  int done = 0;
  auto stage = [&] { return "train " + t.stage(); };
  bool stop = false;  // this rank was cancelled or its progress callback asked to stop
  while (t.step < total && (max_steps < 0 || done < max_steps)) {
    // All ranks stop together, after the same step (Slurm signals every task, not at once).
    if (t.comm->any(stop || control.cancelled(), "the stop check")) {
      summary.termination = Termination::kCancelled;
      break;
    }
    const TrainStep s = step();
    ++done;
    summary.log.push_back(s);
    if (on_step) on_step(s);
    if (t.step % t.cfg.val_steps == 0 || t.step == total) summary.validations.push_back(validate());
    const double minutes =
        std::chrono::duration<double>(Clock::now() - t.last_checkpoint).count() / 60;
    if (t.step % t.cfg.checkpoint_steps == 0 || minutes >= t.cfg.checkpoint_minutes)
      saveCheckpoint();
    if (t.step % t.cfg.checkpoint_steps == 0) t.checkReplicas();
    // The PRN as stage 1 left it: what `--from-prn RUN/prn.pt` starts mesh-head ablations from.
    if (t.step == t.cfg.prn_steps && t.cfg.e2e_steps > 0 && t.comm->root())
      saveWeights(t.out / "prn.pt");
    stop = control.report(
        {static_cast<std::size_t>(t.step), static_cast<std::size_t>(total), stage()});
  }
  if (stop) summary.termination = Termination::kCancelled;
  saveCheckpoint();
  // also when stopped early: usable while training goes on
  if (t.comm->root()) saveWeights(t.out / "weights.pt");
  t.checkReplicas();
  summary.steps = done;
  summary.seconds = std::chrono::duration<double>(Clock::now() - start).count();
  t.pool = nullptr;
  return summary;
}

}  // namespace hmr

// The inference API of the learned engine.
#include <dlfcn.h>
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "hmr/body/rotation.h"
#include "hmr/core/atomic_file.h"
#include "hmr/core/error.h"
#include "hmr/core/random.h"
#include "network.h"

namespace hmr {
namespace {

using Clock = std::chrono::steady_clock;
double msSince(Clock::time_point t) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t).count();
}

std::unique_ptr<LidarHmrNet::Impl> makeImpl(std::shared_ptr<const BodyModel> model,
                                            const NetConfig& config) {
  requireValid(config.Check(), "LiDAR-HMR network config");
  check(model != nullptr, "LidarHmrNet: no body model");
  auto impl = std::make_unique<LidarHmrNet::Impl>();
  impl->model = std::move(model);
  impl->config = config;
  impl->model_hash = bodyModelHash(*impl->model);
  impl->body = net::makeBodyTensors(*impl->model);
  impl->module = net::LidarHmrModule(config, impl->body);
  if (config.shape_head) impl->shape_head = net::ShapeHead(config, impl->body);
  MeshIkOptions ik;
  ik.pose_sweeps = config.ik_pose_sweeps;
  ik.shape_rounds = config.shape_head ? 0 : config.ik_shape_rounds;  // 0: keep the head's betas
  ik.polish_iterations = config.ik_polish_iterations;
  ik.vertex_sigma_m = config.ik_vertex_sigma_m;
  ik.joint_sigma_m = config.ik_joint_sigma_m;
  ik.polish_shape_weight = config.ik_shape_weight;
  impl->ik = std::make_unique<MeshIk>(impl->model, ik);
  if (config.ik_pose_weight > 0) {
    ik.polish_pose_weight = config.ik_pose_weight;
    ik.polish_shape_weight = config.ik_prior_shape_weight;
    impl->ik_prior = std::make_unique<MeshIk>(impl->model, ik);
  }
  return impl;
}

// Flip test: the crop mirrored left to right (y -> -y in the network's frame, where the sensor
// looks along +x) is a mirrored person seen the same way. Its joints, mirrored back with left and
// right swapped, are a second estimate of the crop's.
torch::Tensor mirrorY(const torch::Tensor& xyz) {
  return xyz * torch::tensor({1.0f, -1.0f, 1.0f}, xyz.options());
}

// Each of the 15 joints' left/right counterpart (`with_background`: and the segmentation's
// background class, last, its own), built once.
const torch::Tensor& mirroredJointIndex(bool with_background) {
  static const auto make = [](bool background) {
    std::vector<int64_t> index;
    for (const int joint : kEvalJoints) {
      const int twin = kMirrorJoint[static_cast<std::size_t>(joint)];
      index.push_back(std::find(kEvalJoints.begin(), kEvalJoints.end(), twin) -
                      kEvalJoints.begin());
    }
    if (background) index.push_back(kNetJoints);
    return torch::tensor(index, torch::kLong);
  };
  static const torch::Tensor joints = make(false), classes = make(true);
  return with_background ? classes : joints;
}

// The first `b` crops' PRN output, its joints and segmentation logits the mean of theirs and the
// mirrored copies' (crops b..2b-1) brought back.
net::PrnOutput averageFlips(const net::PrnOutput& both, int64_t b) {
  const auto first = [&](const torch::Tensor& t) { return t.slice(0, 0, b); };
  const torch::Tensor& swap = mirroredJointIndex(false);
  net::PrnOutput out = both;
  out.points = first(both.points);
  out.features = first(both.features);
  out.offsets = first(both.offsets);
  out.voted = first(both.voted);
  out.voted_mask = first(both.voted_mask);
  out.point_tokens = first(both.point_tokens);
  out.joints = 0.5 * (first(both.joints) + mirrorY(both.joints.slice(0, b).index_select(1, swap)));
  out.seg_logits = 0.5 * (first(both.seg_logits) +
                          both.seg_logits.slice(0, b).index_select(2, mirroredJointIndex(true)));
  return out;
}

}  // namespace

LidarHmrNet::LidarHmrNet(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

LidarHmrNet::LidarHmrNet(std::shared_ptr<const BodyModel> model, NetConfig config,
                         std::uint64_t seed) {
  torch::manual_seed(seed);
  impl_ = makeImpl(std::move(model), config);
}

LidarHmrNet::LidarHmrNet(LidarHmrNet&&) noexcept = default;
LidarHmrNet& LidarHmrNet::operator=(LidarHmrNet&&) noexcept = default;
LidarHmrNet::~LidarHmrNet() = default;

void LidarHmrNet::setThreads(int threads) {
  at::set_num_threads(std::max(1, threads));
}

std::string LidarHmrNet::blasLibrary() {
  Dl_info info{};
  void* symbol = dlsym(RTLD_DEFAULT, "sgemm_");
  if (symbol == nullptr || dladdr(symbol, &info) == 0 || info.dli_fname == nullptr) return "none";
  const std::filesystem::path file(info.dli_fname);
  std::error_code ec;
  const std::filesystem::path real = std::filesystem::canonical(file, ec);
  return ec || real == file ? file.string() : fmt::format("{} ({})", file.string(), real.string());
}

const NetConfig& LidarHmrNet::config() const {
  return impl_->config;
}
const BodyModel& LidarHmrNet::model() const {
  return *impl_->model;
}

std::int64_t LidarHmrNet::numParameters() const {
  std::int64_t n = 0;
  for (const auto& p : impl_->module->parameters()) n += p.numel();
  if (impl_->shape_head) {
    for (const auto& p : impl_->shape_head->parameters()) n += p.numel();
  }
  return n;
}

LidarHmrNet::Flops LidarHmrNet::flopsPerPerson() const {
  const net::FlopCount f = net::countFlops(impl_->config, impl_->body);
  return {impl_->config.flip_test ? 2 * f.prn : f.prn, f.mrn, f.mesh_ik};
}

void LidarHmrNet::save(const std::filesystem::path& path) const {
  writeFileAtomically(path, [&](const std::filesystem::path& temp) {
    torch::serialize::OutputArchive archive;
    net::writeModule(archive, impl_->module, impl_->shape_head, impl_->config, impl_->model_hash);
    archive.save_to(temp.string());
  });
}

LidarHmrNet LidarHmrNet::load(const std::filesystem::path& path,
                              std::shared_ptr<const BodyModel> model) {
  check(model != nullptr, "LidarHmrNet::load: no body model");
  if (!std::filesystem::is_regular_file(path))
    throw InputError(fmt::format("{}: no such weights file", path.string()));
  torch::serialize::InputArchive archive;
  try {
    archive.load_from(path.string());
  } catch (const c10::Error&) {
    throw InputError(fmt::format("{}: not a readable LiDAR-HMR weights file", path.string()));
  }
  const NetConfig config = net::readWeightsHeader(archive, bodyModelHash(*model), path.string());
  auto impl = makeImpl(std::move(model), config);
  try {
    torch::serialize::InputArchive sub;
    archive.read("model", sub);
    impl->module->load(sub);
    if (impl->shape_head) {
      torch::serialize::InputArchive head;
      archive.read("shape_head", head);
      impl->shape_head->load(head);
    }
  } catch (const c10::Error& e) {
    throw InputError(fmt::format("{}: weights do not match the network they describe: {}",
                                 path.string(), e.what_without_backtrace()));
  }
  return LidarHmrNet(std::move(impl));
}

NetResult LidarHmrNet::infer(const PointCloud& crop) const {
  return std::move(infer(std::vector<PointCloud>{crop}).front());
}

std::vector<NetResult> LidarHmrNet::infer(const std::vector<PointCloud>& crops) const {
  const auto t0 = Clock::now();
  Impl& m = *impl_;
  torch::NoGradGuard guard;
  m.module->eval();
  const auto b = static_cast<int64_t>(crops.size());
  if (b == 0) return {};
  const int64_t n = m.config.num_points;
  std::vector<NetResult> out(crops.size());
  std::vector<std::vector<int>> finite(crops.size()), chosen(crops.size());
  std::vector<net::CropFrame> frames(crops.size());
  torch::Tensor points = torch::zeros({b, n, 3}, torch::kFloat);
  auto pa = points.accessor<float, 3>();
  for (std::size_t c = 0; c < crops.size(); ++c) {
    const PointCloud& crop = crops[c];
    for (std::size_t i = 0; i < crop.points.size(); ++i) {
      if (crop.points[i].allFinite()) finite[c].push_back(static_cast<int>(i));
    }
    if (finite[c].empty())
      throw InputError(fmt::format(
          "LiDAR-HMR: crop {} holds no points{}: the network needs at least one point of the "
          "person",
          c, crop.points.empty() ? "" : " with finite coordinates"));
    frames[c] = net::cropFrame(crop.points, finite[c]);
    out[c].centre = frames[c].centre;
    chosen[c] = resampleIndices(finite[c].size(), static_cast<std::size_t>(n),
                                mixSeed(0x6e6574, finite[c].size()));
    for (int64_t j = 0; j < n; ++j) {
      const Eigen::Vector3f p = frames[c].toNet(
          crop.points[static_cast<std::size_t>(finite[c][static_cast<std::size_t>(chosen[c][j])])]);
      for (int k = 0; k < 3; ++k) pa[static_cast<int64_t>(c)][j][k] = p[k];
    }
  }
  const auto t1 = Clock::now();
  const net::PrnOutput prn =
      m.config.flip_test ? averageFlips(m.module->prn(torch::cat({points, mirrorY(points)})), b)
                         : m.module->prn(points);
  const auto t2 = Clock::now();
  const net::MrnOutput mrn = m.module->mrn(prn);
  const torch::Tensor head_betas =
      m.shape_head ? m.shape_head->forward(prn, mrn).to(torch::kDouble).contiguous()
                   : torch::Tensor();
  const auto t3 = Clock::now();
  // One after another, on this thread: the MeshIK and its polish without the pose prior (`free`),
  // then the polish continued under it (`ik`; the same body when ik_pose_weight is 0).
  std::vector<MeshIkResult> free, ik;
  for (std::size_t c = 0; c < crops.size(); ++c) {
    const auto ci = static_cast<int64_t>(c);
    KeypointSet joints;  // the PRN's, in the network's frame
    const Points3 prn_joints = net::toPoints(prn.joints[ci]);
    for (std::size_t e = 0; e < kEvalJoints.size(); ++e) {
      joints.positions.row(kEvalJoints[e]) = prn_joints.row(static_cast<Eigen::Index>(e));
      joints.weight[static_cast<std::size_t>(kEvalJoints[e])] = 1;
    }
    const Points3 mesh = net::toPoints(mrn.levels[0][ci]);
    Eigen::VectorXd betas;
    if (head_betas.defined())
      betas =
          Eigen::Map<const Eigen::VectorXd>(head_betas[ci].data_ptr<double>(), head_betas.size(1));
    // With the shape head its betas start the shape and centre both polishes' betas priors.
    const Eigen::VectorXd* head = head_betas.defined() ? &betas : nullptr;
    free.push_back(m.ik->solve(mesh, head, &joints, head));
    ik.push_back(m.ik_prior ? m.ik_prior->refine(mesh, free.back().params, &joints, head)
                            : free.back());
  }
  const auto t4 = Clock::now();
  NetTimings times;
  times.prepare_ms = std::chrono::duration<double, std::milli>(t1 - t0).count();
  times.prn_ms = std::chrono::duration<double, std::milli>(t2 - t1).count();
  times.mrn_ms = std::chrono::duration<double, std::milli>(t3 - t2).count();
  times.mesh_ik_ms = std::chrono::duration<double, std::milli>(t4 - t3).count();

  const torch::Tensor background = torch::softmax(prn.seg_logits, -1).select(2, kNetJoints);
  for (std::size_t c = 0; c < crops.size(); ++c) {
    NetResult& r = out[c];
    const auto ci = static_cast<int64_t>(c);
    const net::CropFrame& frame = frames[c];
    const auto back = [&](const Points3& q) {
      Points3 p(q.rows(), 3);
      for (Eigen::Index i = 0; i < q.rows(); ++i) p.row(i) = frame.fromNet(q.row(i));
      return p;
    };
    const Points3 joints = back(net::toPoints(prn.joints[ci])),
                  voted = back(net::toPoints(prn.voted[ci]));
    for (int k = 0; k < kNetJoints; ++k) {
      r.prn_joints.row(k) = joints.row(k);
      r.voted[static_cast<std::size_t>(k)] = prn.voted_mask[ci][k].item<bool>();
      r.voted_joints.row(k) = r.voted[static_cast<std::size_t>(k)]
                                  ? Eigen::RowVector3d(voted.row(k))
                                  : Eigen::RowVector3d::Constant(std::nan(""));
    }
    for (const torch::Tensor& level : mrn.levels)
      r.levels.push_back(back(net::toPoints(level[ci])));
    // A MeshIK body in the crop's frame: its joints, and its parameters with the root's
    // rotation turned back (the body's in the network's frame).
    const auto toCrop = [&](const MeshIkResult& body, BodyParams& params,
                            JointPositions& body_joints) {
      ForwardOptions joints_only;
      joints_only.vertices = false;
      const Points3 ij = back(m.model->forward(body.params, joints_only).joints);
      for (int k = 0; k < kNumJoints; ++k) body_joints.row(k) = ij.row(k);
      params.pose = body.params.pose;
      params.pose.row(0) = matrixToAxisAngle(frame.rotation.transpose() *
                                             axisAngleToMatrix(body.params.pose.row(0).transpose()))
                               .transpose();
      params.betas = body.params.betas;
      params.transl =
          body_joints.row(0).transpose() - m.model->restJoints(params.betas).row(0).transpose();
    };
    r.vertices = back(ik[c].vertices);
    toCrop(ik[c], r.params, r.joints);
    toCrop(free[c], r.free_params, r.free_joints);
    // Per input point: the sampled copies' mean, or the nearest sampled point's value.
    const torch::Tensor bg = background[ci].contiguous();
    const auto bga = bg.accessor<float, 1>();
    const PointCloud& crop = crops[c];
    std::vector<double> sum(crop.points.size(), 0.0);
    std::vector<int> count(crop.points.size(), 0);
    for (int64_t j = 0; j < n; ++j) {
      const auto i = static_cast<std::size_t>(finite[c][static_cast<std::size_t>(chosen[c][j])]);
      sum[i] += 1.0 - bga[j];
      ++count[i];
    }
    r.person_confidence.assign(crop.points.size(), 0.0f);
    std::vector<int> missing;
    for (const int i : finite[c]) {
      const auto ui = static_cast<std::size_t>(i);
      if (count[ui] > 0) {
        r.person_confidence[ui] = static_cast<float>(sum[ui] / count[ui]);
      } else {
        missing.push_back(i);
      }
    }
    if (!missing.empty()) {
      torch::Tensor q = torch::empty({static_cast<int64_t>(missing.size()), 3}, torch::kFloat);
      auto qa = q.accessor<float, 2>();
      for (std::size_t i = 0; i < missing.size(); ++i) {
        const Eigen::Vector3f p =
            frames[c].toNet(crop.points[static_cast<std::size_t>(missing[i])]);
        for (int k = 0; k < 3; ++k) qa[static_cast<int64_t>(i)][k] = p[k];
      }
      const torch::Tensor nearest = torch::cdist(q, points[ci]).argmin(1).contiguous();
      const auto na = nearest.accessor<int64_t, 1>();
      for (std::size_t i = 0; i < missing.size(); ++i)
        r.person_confidence[static_cast<std::size_t>(missing[i])] =
            1.0f - bga[na[static_cast<int64_t>(i)]];
    }
  }
  times.total_ms = msSince(t0);
  for (NetResult& r : out) r.timings = times;
  return out;
}

}  // namespace hmr

namespace hmr {

LidarHmrNet::IkResult LidarHmrNet::meshIk(const Points3& mesh) const {
  const Impl& m = *impl_;
  if (mesh.rows() != m.body.num_vertices)
    throw InputError(fmt::format("MeshIK: mesh has {} vertices, the model {}", mesh.rows(),
                                 m.body.num_vertices));
  torch::NoGradGuard guard;
  const net::IkOutput ik =
      net::meshIk(m.body, net::toTensor(mesh).unsqueeze(0), net::ikSettings(m.config));
  IkResult r;
  r.vertices = net::toPoints(ik.vertices[0]);
  const Points3 j = net::toPoints(ik.joints[0]);
  for (int k = 0; k < kNumJoints; ++k) r.joints.row(k) = j.row(k);
  const torch::Tensor local = ik.local[0].contiguous();
  for (int k = 0; k < kNumJoints; ++k) {
    Eigen::Matrix3d rot;
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) rot(a, b) = local[k][a][b].item<double>();
    r.params.pose.row(k) = matrixToAxisAngle(rot).transpose();
  }
  const torch::Tensor betas = ik.betas[0].contiguous();
  r.params.betas = Eigen::Map<const Eigen::VectorXd>(betas.data_ptr<double>(), betas.numel());
  r.params.transl =
      r.joints.row(0).transpose() - m.model->restJoints(r.params.betas).row(0).transpose();
  return r;
}

}  // namespace hmr

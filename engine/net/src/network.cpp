// The LiDAR-HMR network's modules (libtorch): the body as tensors, the blocks, the PRN, the MRN
// and the shape head. MeshIK and skinning: network_ik.cpp; losses: network_losses.cpp; weights
// and FLOPs: network_weights.cpp.
#include "network.h"

#include <fmt/format.h>

#include <Eigen/Geometry>
#include <Eigen/SparseCore>
#include <cmath>
#include <nlohmann/json.hpp>
#include <set>

#include "hmr/core/error.h"

namespace hmr::net {
namespace {

using torch::indexing::Slice;

torch::Tensor denseOf(const Eigen::SparseMatrix<double, Eigen::RowMajor>& m) {
  torch::Tensor t = torch::zeros({m.rows(), m.cols()}, torch::kDouble);
  auto a = t.accessor<double, 2>();
  for (Eigen::Index r = 0; r < m.outerSize(); ++r) {
    for (Eigen::SparseMatrix<double, Eigen::RowMajor>::InnerIterator it(m, r); it; ++it)
      a[it.row()][it.col()] = it.value();
  }
  return t;
}

torch::Tensor longOf(const std::vector<std::int64_t>& v) {
  return torch::tensor(v, torch::kLong);
}

// Weighted orthogonal Procrustes: R maps the rows `a` onto `b` for H = sum w a b^T (B x 3 x 3),
// R = V D U^T for H = U S V^T with D = diag(1, 1, det(V U^T)).
//
// The gradient is that of the orthogonal polar factor, not torch's SVD backward: for
// M = H^T = R P with P = U diag(sigma) U^T (sigma = S D, the last one signed), dR = R Omega with
// U^T Omega U = C / (sigma_i + sigma_j), C = U^T (R^T dM - dM^T R) U. Only sums of singular
// values appear, so repeated singular values (a symmetric or collapsed vertex set, common for
// an untrained mesh) are harmless, where the SVD's own backward divides by their differences
// and gives non-finite gradients. Sums near zero (a set collapsed to a line) are clamped.
struct ProcrustesFn : torch::autograd::Function<ProcrustesFn> {
  static torch::Tensor forward(torch::autograd::AutogradContext* ctx, const torch::Tensor& h) {
    auto [u, s, vh] = torch::linalg_svd(h, /*full_matrices=*/false, c10::nullopt);
    const torch::Tensor v = vh.transpose(1, 2);
    torch::Tensor d = torch::sign(torch::linalg_det(torch::matmul(v, u.transpose(1, 2))));
    d = torch::where(d == 0, torch::ones_like(d), d);
    torch::Tensor diag = torch::ones({h.size(0), 3}, h.options());
    diag = torch::cat({diag.index({Slice(), Slice(0, 2)}), d.unsqueeze(1)}, 1);
    const torch::Tensor r = torch::matmul(v * diag.unsqueeze(1), u.transpose(1, 2));
    ctx->save_for_backward({u, s * diag, r});
    return r;
  }
  static torch::autograd::variable_list backward(torch::autograd::AutogradContext* ctx,
                                                 torch::autograd::variable_list grads) {
    const auto saved = ctx->get_saved_variables();
    const torch::Tensor &u = saved[0], &sigma = saved[1], &r = saved[2];
    const torch::Tensor k = torch::matmul(
        u.transpose(1, 2), torch::matmul(r.transpose(1, 2), torch::matmul(grads[0], u)));
    const torch::Tensor floor = 1e-6 * sigma.abs().amax(1, true).view({-1, 1, 1}) + 1e-12;
    const torch::Tensor sum = torch::max(sigma.unsqueeze(2) + sigma.unsqueeze(1), floor);
    torch::Tensor z = k / sum;
    z = z - torch::diag_embed(torch::diagonal(z, 0, 1, 2));
    const torch::Tensor y = torch::matmul(u, torch::matmul(z, u.transpose(1, 2)));
    return {torch::matmul(y.transpose(1, 2) - y, r.transpose(1, 2))};
  }
};

// k nearest neighbours within each sample of B x N x 3: flat indices into the B*N rows.
torch::Tensor knnDense(const torch::Tensor& points, int k) {
  torch::NoGradGuard guard;
  const int64_t b = points.size(0), n = points.size(1);
  const int64_t kk = std::min<int64_t>(k, n);
  // Copies of a point (a sparse crop padded to the network's count) come after the distinct
  // points, or they would fill its neighbourhood.
  torch::Tensor d = torch::cdist(points, points);
  d = d.masked_fill((d < 1e-6) & torch::eye(n, torch::kBool).logical_not().unsqueeze(0), 1e3);
  torch::Tensor idx = std::get<1>(d.topk(kk, -1, false, true));
  if (kk < k)
    idx = torch::cat({idx, idx.index({Slice(), Slice(), Slice(0, 1)}).expand({b, n, k - kk})}, 2);
  idx = idx + (torch::arange(b, torch::kLong) * n).view({b, 1, 1});
  return idx.reshape({b * n, k});
}

// k nearest neighbours of flat points whose samples are contiguous (counts per sample).
torch::Tensor knnFlat(const torch::Tensor& pos, const torch::Tensor& counts, int k) {
  torch::NoGradGuard guard;
  std::vector<torch::Tensor> parts;
  int64_t start = 0;
  const auto c = counts.accessor<int64_t, 1>();
  for (int64_t b = 0; b < counts.size(0); ++b) {
    const int64_t n = c[b];
    if (n == 0) continue;
    const torch::Tensor sub = pos.narrow(0, start, n);
    const int64_t kk = std::min<int64_t>(k, n);
    torch::Tensor idx = std::get<1>(torch::cdist(sub, sub).topk(kk, -1, false, true));
    if (kk < k) idx = torch::cat({idx, idx.index({Slice(), Slice(0, 1)}).expand({n, k - kk})}, 1);
    parts.push_back(idx + start);
    start += n;
  }
  return torch::cat(parts, 0);
}

struct Pooled {
  torch::Tensor pos, batch, counts, inverse;  // pooled positions, sample ids, per-sample counts
};

Pooled gridPool(const torch::Tensor& pos, const torch::Tensor& batch, double grid, int64_t b) {
  torch::NoGradGuard guard;
  const torch::Tensor cell = torch::floor(pos / grid).to(torch::kLong).clamp(-32000, 32000) + 32768;
  const torch::Tensor key =
      (((batch * 65536 + cell.select(1, 0)) * 65536 + cell.select(1, 1)) * 65536) +
      cell.select(1, 2);
  auto [uniq, inverse] = at::_unique(key, /*sorted=*/true, /*return_inverse=*/true);
  const int64_t m = uniq.size(0);
  Pooled p;
  p.inverse = inverse;
  const torch::Tensor ones = torch::ones({pos.size(0)}, pos.options());
  const torch::Tensor count = torch::zeros({m}, pos.options()).index_add_(0, inverse, ones);
  p.pos = torch::zeros({m, 3}, pos.options()).index_add_(0, inverse, pos) / count.unsqueeze(1);
  p.batch = torch::div(uniq, int64_t{65536} * 65536 * 65536, "floor");
  p.counts = torch::bincount(p.batch, {}, b);
  return p;
}

torch::nn::Sequential mlp(int in, int hidden, int out) {
  return torch::nn::Sequential(torch::nn::Linear(in, hidden), torch::nn::ReLU(),
                               torch::nn::Linear(hidden, out));
}

}  // namespace

torch::Tensor procrustes(const torch::Tensor& h) {
  return ProcrustesFn::apply(h);
}

torch::Tensor toTensor(const Points3& p) {
  return torch::from_blob(const_cast<double*>(p.data()), {p.rows(), 3}, torch::kDouble).clone();
}

Points3 toPoints(const torch::Tensor& t) {
  const torch::Tensor d = t.detach().to(torch::kDouble).contiguous().view({-1, 3});
  Points3 out(d.size(0), 3);
  std::memcpy(out.data(), d.data_ptr<double>(),
              sizeof(double) * static_cast<std::size_t>(d.numel()));
  return out;
}

BodyTensors makeBodyTensors(const BodyModel& model) {
  const BodyModelData& d = model.data();
  BodyTensors b;
  b.num_vertices = model.numVertices();
  b.num_betas = model.numBetas();
  const int64_t v = b.num_vertices;
  b.v_template = toTensor(d.v_template);
  b.shapedirs = torch::from_blob(const_cast<double*>(d.shapedirs.data()),
                                 {d.shapedirs.cols(), d.shapedirs.rows()}, torch::kDouble)
                    .t()
                    .contiguous()
                    .view({v, 3, b.num_betas});  // Eigen is column-major
  if (d.posedirs.size() > 0) {
    b.posedirs = torch::from_blob(const_cast<double*>(d.posedirs.data()),
                                  {d.posedirs.cols(), d.posedirs.rows()}, torch::kDouble)
                     .t()
                     .contiguous()
                     .view({v, 3, d.posedirs.cols()});
  }
  b.j_regressor = denseOf(d.j_regressor);
  b.weights = denseOf(d.weights);
  b.faces = torch::from_blob(const_cast<int*>(d.faces.data()), {d.faces.rows(), 3}, torch::kInt)
                .to(torch::kLong);
  b.parents.assign(d.parents.begin(), d.parents.end());
  // MeshIK vertex sets: as MeshIk (weight > 0.85, lower thresholds below 8 vertices).
  for (int k = 0; k < kNumJoints; ++k) {
    std::vector<std::int64_t> set;
    for (const double threshold : {0.85, 0.6, 0.4, 0.2}) {
      set.clear();
      for (Eigen::Index i = 0; i < d.weights.rows(); ++i) {
        if (d.weights.coeff(i, k) > threshold) set.push_back(i);
      }
      if (set.size() >= 8) break;
    }
    const torch::Tensor idx = longOf(set);
    b.ik_sets.push_back(idx);
    b.ik_weights.push_back(b.weights.index_select(0, idx));
  }
  b.shape_rows = torch::arange(0, v, 16, torch::kLong);
  const MeshHierarchy& h = d.hierarchy;
  for (int l = 0; l < h.numLevels(); ++l) {
    const HierarchyLevel& lv = h.level(l);
    BodyTensors::Level L;
    L.num_vertices = lv.num_vertices;
    if (l > 0) {
      std::vector<std::int64_t> parent(lv.parent.begin(), lv.parent.end()), slot(parent.size());
      std::vector<int> seen(static_cast<std::size_t>(lv.num_vertices), 0);
      for (std::size_t i = 0; i < parent.size(); ++i)
        slot[i] = std::min(1, seen[static_cast<std::size_t>(parent[i])]++);
      L.parent = longOf(parent);
      L.child_slot = longOf(slot);
      std::vector<double> count(seen.begin(), seen.end());
      L.child_count = torch::tensor(count, torch::kDouble);
    }
    const auto a = h.normalizedAdjacency(l);
    std::vector<std::int64_t> rows, cols;
    std::vector<float> vals;
    for (Eigen::Index r = 0; r < a.outerSize(); ++r) {
      for (Eigen::SparseMatrix<double, Eigen::RowMajor>::InnerIterator it(a, r); it; ++it) {
        rows.push_back(it.row());
        cols.push_back(it.col());
        vals.push_back(static_cast<float>(it.value()));
      }
    }
    L.adjacency = torch::sparse_coo_tensor(torch::stack({longOf(rows), longOf(cols)}),
                                           torch::tensor(vals, torch::kFloat),
                                           {lv.num_vertices, lv.num_vertices})
                      .coalesce();
    std::set<std::pair<int, int>> edges;
    std::vector<std::int64_t> f;
    for (Eigen::Index i = 0; i < lv.faces.rows(); ++i) {
      for (int c = 0; c < 3; ++c) {
        const int p = lv.faces(i, c), q = lv.faces(i, (c + 1) % 3);
        if (p != q) edges.emplace(std::min(p, q), std::max(p, q));
        f.push_back(lv.faces(i, c));
      }
    }
    std::vector<std::int64_t> e;
    for (const auto& [p, q] : edges) {
      e.push_back(p);
      e.push_back(q);
    }
    L.edges = longOf(e).view({-1, 2});
    L.faces = longOf(f).view({-1, 3});
    b.levels.push_back(L);
  }
  check(!b.levels.empty(), "body model without a vertex hierarchy");
  return b;
}

std::vector<torch::Tensor> coarsenLevels(const BodyTensors& body, const torch::Tensor& level0) {
  std::vector<torch::Tensor> out{level0};
  for (std::size_t l = 1; l < body.levels.size(); ++l) {
    const auto& L = body.levels[l];
    const torch::Tensor sum = torch::zeros({level0.size(0), L.num_vertices, 3}, level0.options())
                                  .index_add_(1, L.parent, out.back());
    out.push_back(sum / L.child_count.to(level0.dtype()).view({1, -1, 1}));
  }
  return out;
}

// ---------------------------------------------------------------- blocks

AttentionBlockImpl::AttentionBlockImpl(int dim, int heads) : dim_(dim), heads_(heads) {
  n1 = register_module("n1", torch::nn::LayerNorm(torch::nn::LayerNormOptions({dim})));
  n2 = register_module("n2", torch::nn::LayerNorm(torch::nn::LayerNormOptions({dim})));
  qkv = register_module("qkv", torch::nn::Linear(dim, 3 * dim));
  proj = register_module("proj", torch::nn::Linear(dim, dim));
  ff1 = register_module("ff1", torch::nn::Linear(dim, 2 * dim));
  ff2 = register_module("ff2", torch::nn::Linear(2 * dim, dim));
}

torch::Tensor AttentionBlockImpl::forward(const torch::Tensor& x) {
  const int64_t b = x.size(0), s = x.size(1), hd = dim_ / heads_;
  const torch::Tensor q3 = qkv(n1(x)).view({b, s, 3, heads_, hd}).permute({2, 0, 3, 1, 4});
  const torch::Tensor att =
      torch::softmax(torch::matmul(q3[0], q3[1].transpose(-2, -1)) / std::sqrt(double(hd)), -1);
  const torch::Tensor o = torch::matmul(att, q3[2]).transpose(1, 2).reshape({b, s, dim_});
  torch::Tensor y = x + proj(o);
  return y + ff2(torch::gelu(ff1(n2(y))));
}

GvaBlockImpl::GvaBlockImpl(int channels, int groups, double scale)
    : c_(channels), g_(groups), scale_(scale) {
  n1 = register_module("n1", torch::nn::LayerNorm(torch::nn::LayerNormOptions({channels})));
  n2 = register_module("n2", torch::nn::LayerNorm(torch::nn::LayerNormOptions({channels})));
  q = register_module("q", torch::nn::Linear(channels, channels));
  k = register_module("k", torch::nn::Linear(channels, channels));
  v = register_module("v", torch::nn::Linear(channels, channels));
  pe1 = register_module("pe1", torch::nn::Linear(3, channels));
  pe2 = register_module("pe2", torch::nn::Linear(channels, channels));
  w1 = register_module("w1", torch::nn::Linear(channels, groups));
  w2 = register_module("w2", torch::nn::Linear(groups, groups));
  proj = register_module("proj", torch::nn::Linear(channels, channels));
  ff1 = register_module("ff1", torch::nn::Linear(channels, 2 * channels));
  ff2 = register_module("ff2", torch::nn::Linear(2 * channels, channels));
}

torch::Tensor GvaBlockImpl::forward(const torch::Tensor& x, const torch::Tensor& pos,
                                    const torch::Tensor& nbr) {
  const int64_t m = x.size(0), kn = nbr.size(1);
  const torch::Tensor h = n1(x), flat = nbr.reshape({-1});
  const torch::Tensor qi = q(h).unsqueeze(1);
  const torch::Tensor kj = k(h).index_select(0, flat).view({m, kn, c_});
  const torch::Tensor vj = v(h).index_select(0, flat).view({m, kn, c_});
  const torch::Tensor rel =
      (pos.index_select(0, flat).view({m, kn, 3}) - pos.unsqueeze(1)) / scale_;
  const torch::Tensor pe = pe2(torch::relu(pe1(rel)));
  const torch::Tensor w = torch::softmax(w2(torch::relu(w1(qi - kj + pe))), 1);  // M x K x G
  const torch::Tensor val = (vj + pe).view({m, kn, g_, c_ / g_});
  const torch::Tensor o = (w.unsqueeze(-1) * val).sum(1).reshape({m, c_});
  torch::Tensor y = x + proj(o);
  return y + ff2(torch::gelu(ff1(n2(y))));
}

GraphConvImpl::GraphConvImpl(int dim) {
  norm = register_module("norm", torch::nn::LayerNorm(torch::nn::LayerNormOptions({dim})));
  l1 = register_module("l1", torch::nn::Linear(dim, dim));
  l2 = register_module("l2", torch::nn::Linear(dim, dim));
}

torch::Tensor GraphConvImpl::forward(const torch::Tensor& x, const torch::Tensor& adjacency) {
  const int64_t b = x.size(0), n = x.size(1), d = x.size(2);
  const torch::Tensor h = l1(norm(x)).permute({1, 0, 2}).reshape({n, b * d});
  const torch::Tensor g = torch::mm(adjacency, h).view({n, b, d}).permute({1, 0, 2});
  return x + l2(torch::relu(g));
}

CropFrame cropFrame(const std::vector<Eigen::Vector3f>& points, const std::vector<int>& finite) {
  CropFrame f;
  if (points.empty()) return f;
  const auto at = [&](std::size_t k) {
    return points[finite.empty() ? k : static_cast<std::size_t>(finite[k])];
  };
  const std::size_t n = finite.empty() ? points.size() : finite.size();
  Eigen::Vector3f lo = at(0), hi = lo;
  for (std::size_t k = 1; k < n; ++k) {
    lo = lo.cwiseMin(at(k));
    hi = hi.cwiseMax(at(k));
  }
  f.centre = (0.5f * (lo + hi)).cast<double>();
  const double azimuth = std::atan2(f.centre.y(), f.centre.x());
  f.rotation = Eigen::AngleAxisd(-azimuth, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return f;
}

// ---------------------------------------------------------------- the network

namespace {
// libtorch 1.13 warns on stderr that scatter_reduce (the grid pooling's max) "is in beta" the
// first time it runs; every user command printed it. Other warnings still print. c10's warning
// handler is per thread, so each thread that runs the network installs it (a pipeline runs
// persons on worker threads, not the one that built the module).
struct QuietBetaWarnings : c10::WarningHandler {
  void process(const c10::SourceLocation& where, const std::string& msg,
               const bool verbatim) override {
    if (msg.find("is in beta") != std::string::npos) return;
    c10::WarningHandler::process(where, msg, verbatim);
  }
};

void quietBetaWarningsOnThisThread() {
  static QuietBetaWarnings quiet;
  thread_local const bool installed = (c10::Warning::set_warning_handler(&quiet), true);
  (void)installed;
}
}  // namespace

LidarHmrModuleImpl::LidarHmrModuleImpl(const NetConfig& config, const BodyTensors& body)
    : cfg(config), body_(&body) {
  const auto& ch = cfg.channels;
  const int c0 = ch[0], d = cfg.token_dim;
  embed = register_module("embed", torch::nn::Linear(3, c0));
  // The neighbour spacing of level s: about half the first grid cell at the points, the cell
  // size of the grid that pooled the level otherwise.
  const auto spacing = [&](std::size_t s) {
    return s == 0 ? 0.5 * cfg.grid_m[0] : cfg.grid_m[s - 1];
  };
  for (std::size_t s = 0; s < ch.size(); ++s) {
    enc.push_back(
        register_module(fmt::format("enc{}", s), GvaBlock(ch[s], cfg.groups, spacing(s))));
    if (s > 0) {
      down.push_back(
          register_module(fmt::format("down{}", s), torch::nn::Linear(ch[s - 1], ch[s])));
      up.push_back(register_module(fmt::format("up{}", s), torch::nn::Linear(ch[s], ch[s - 1])));
      dec.push_back(register_module(fmt::format("dec{}", s),
                                    GvaBlock(ch[s - 1], cfg.groups, spacing(s - 1))));
    }
  }
  offset_head = register_module("offset_head", mlp(3 * c0, 64, 3));
  seg_head = register_module("seg_head", mlp(3 * c0, 64, kNetJoints + 1));
  joint_in = register_module("joint_in", torch::nn::Linear(4, d));
  point_in = register_module("point_in", torch::nn::Linear(c0 + 3, d));
  joint_embed = register_parameter("joint_embed", torch::randn({kNetJoints, d}));
  for (int i = 0; i < 2; ++i)
    refine.push_back(register_module(fmt::format("refine{}", i), AttentionBlock(d, cfg.heads)));
  refine_out = register_module("refine_out", mlp(d, d, 3));
  const torch::Tensor t = body.v_template.to(torch::kFloat);
  const torch::Tensor centred = t - (std::get<0>(t.max(0)) + std::get<0>(t.min(0))) / 2;
  for (const auto& L : body.levels) level_sizes.push_back(L.num_vertices);
  if (cfg.mesh_head == "direct") {
    // Starts at the template (centred on its bounding box, as the network frame centres a crop).
    direct = register_module("direct", mlp(2 * c0 + 3 * kNetJoints, 256, 3 * body.num_vertices));
    torch::NoGradGuard guard;
    auto last = direct->ptr<torch::nn::LinearImpl>(2);
    last->weight.zero_();
    last->bias.copy_(centred.reshape({-1}));
    return;
  }
  // MRN
  const int top = static_cast<int>(body.levels.size()) - 1;
  start_tokens =
      register_module("start_tokens", torch::nn::Linear(3 * kNetJoints, level_sizes[top] * d));
  start_pos = register_module("start_pos", torch::nn::Linear(3 * kNetJoints, level_sizes[top] * 3));
  mrn_points = register_module("mrn_points", torch::nn::Linear(d, d));
  for (int l = 0; l <= top; ++l) {
    const int n = level_sizes[static_cast<std::size_t>(l)];
    if (n <= cfg.attention_max_vertices) {
      attention_index.push_back(static_cast<int>(level_attention.size()));
      level_attention.push_back(
          register_module(fmt::format("level{}_attention", l), AttentionBlock(d, cfg.heads)));
    } else {
      attention_index.push_back(-1);
    }
    level_gcn.push_back(register_module(fmt::format("level{}_gcn", l), GraphConv(d)));
    level_embed.push_back(
        n <= cfg.embed_max_vertices
            ? register_parameter(fmt::format("level{}_embed", l), torch::randn({n, d}) * 0.02)
            : torch::Tensor());
  }
  child0 = register_module("child0", torch::nn::Linear(d, d));
  child1 = register_module("child1", torch::nn::Linear(d, d));
  // The decoder sees normalised tokens (their scale grows as the children add to their
  // parents' features) and starts at zero, so an untrained MRN returns its start positions;
  // those start as the model's template at the coarsest level (centred on its bounding box,
  // as the network frame centres a crop), not as a random cloud metres wide, which kept the
  // first end-to-end steps far from any body.
  decoder = register_module(
      "decoder",
      torch::nn::Sequential(torch::nn::LayerNorm(torch::nn::LayerNormOptions({d})),
                            torch::nn::Linear(d, 32), torch::nn::ReLU(), torch::nn::Linear(32, 3)));
  {
    torch::NoGradGuard guard;
    auto last = decoder->ptr<torch::nn::LinearImpl>(3);
    last->weight.zero_();
    last->bias.zero_();
    const torch::Tensor coarse =
        coarsenLevels(body, centred.unsqueeze(0))[static_cast<std::size_t>(top)][0];
    start_pos->weight.mul_(0.1);
    start_pos->bias.copy_(coarse.reshape({-1}));
  }
}

namespace {
// Pairwise distances of B x n x 3 points, the upper triangle: B x n(n-1)/2.
torch::Tensor pairwiseDistances(const torch::Tensor& p) {
  const int64_t n = p.size(1);
  const torch::Tensor iu = torch::triu_indices(n, n, 1);
  const torch::Tensor d = p.index_select(1, iu[0]) - p.index_select(1, iu[1]);
  return (d.pow(2).sum(-1) + 1e-12).sqrt();
}
}  // namespace

int64_t shapePooled(const NetConfig& c) {
  return 2 * c.channels[0] + c.token_dim;
}
int64_t shapeInputs(const NetConfig& c, const BodyTensors& body) {
  const int64_t top = body.levels.back().num_vertices;
  return kNetJoints * (kNetJoints - 1) / 2 + top * (top - 1) / 2 + 2 * kNetJoints + shapePooled(c);
}

ShapeHeadImpl::ShapeHeadImpl(const NetConfig& config, const BodyTensors& body) {
  pooled_norm = register_module(
      "pooled_norm", torch::nn::LayerNorm(torch::nn::LayerNormOptions({shapePooled(config)})));
  mlp = register_module(
      "mlp",
      torch::nn::Sequential(torch::nn::Linear(shapeInputs(config, body), kShapeHidden),
                            torch::nn::ReLU(), torch::nn::Linear(kShapeHidden, kShapeHidden),
                            torch::nn::ReLU(), torch::nn::Linear(kShapeHidden, body.num_betas)));
  // Starts at the mean shape (betas 0).
  torch::NoGradGuard guard;
  auto last = mlp->ptr<torch::nn::LinearImpl>(4);
  last->weight.mul_(0.1);
  last->bias.zero_();
}

torch::Tensor ShapeHeadImpl::forward(const PrnOutput& prn, const MrnOutput& mrn) {
  const torch::Tensor pooled = torch::cat(
      {prn.features.mean(1), std::get<0>(prn.features.max(1)), prn.point_tokens.mean(1)}, 1);
  // Girth: per joint, the segmentation-weighted mean distance of its points from the joint (the
  // surface lies about a limb's radius from its joint whichever side the sensor saw), and the
  // log of their total weight (how much of that part was seen).
  const torch::Tensor p =
      torch::softmax(prn.seg_logits, -1).index({Slice(), Slice(), Slice(0, kNetJoints)});
  const torch::Tensor mass = p.sum(1);  // B x 15
  const torch::Tensor radius = (p * torch::cdist(prn.points, prn.joints)).sum(1) / (mass + 1e-3);
  return mlp->forward(
      torch::cat({pairwiseDistances(prn.joints), pairwiseDistances(mrn.levels.back()), radius,
                  torch::log1p(mass), pooled_norm(pooled)},
                 1));
}

bool isMeshHeadParameter(const std::string& name) {
  // The modules the constructor registers after the PRN's (level{l}_* are per level).
  const std::string top = name.substr(0, name.find('.'));
  return top.rfind("level", 0) == 0 || top == "start_tokens" || top == "start_pos" ||
         top == "mrn_points" || top == "child0" || top == "child1" || top == "decoder" ||
         top == "direct";
}

PrnOutput LidarHmrModuleImpl::prn(const torch::Tensor& points) {
  quietBetaWarningsOnThisThread();
  const int64_t b = points.size(0), n = points.size(1);
  const int k = cfg.neighbours;
  const std::size_t stages = cfg.channels.size();
  std::vector<torch::Tensor> pos{points.reshape({b * n, 3})}, nbr{knnDense(points, k)}, inv{{}};
  std::vector<torch::Tensor> skip;
  torch::Tensor batch = torch::arange(b, torch::kLong).repeat_interleave(n);
  torch::Tensor x = enc[0](embed(pos[0]), pos[0], nbr[0]);
  for (std::size_t s = 1; s < stages; ++s) {
    skip.push_back(x);
    const Pooled p = gridPool(pos.back(), batch, cfg.grid_m[s - 1], b);
    const torch::Tensor f = down[s - 1](x);
    x = torch::zeros({p.pos.size(0), f.size(1)}, f.options())
            .scatter_reduce(0, p.inverse.unsqueeze(1).expand({-1, f.size(1)}), f, "amax", false);
    pos.push_back(p.pos);
    inv.push_back(p.inverse);
    nbr.push_back(knnFlat(p.pos, p.counts, k));
    batch = p.batch;
    x = enc[s](x, pos.back(), nbr.back());
  }
  for (std::size_t s = stages - 1; s >= 1; --s) {
    x = skip[s - 1] + up[s - 1](x).index_select(0, inv[s]);
    x = dec[s - 1](x, pos[s - 1], nbr[s - 1]);
  }
  PrnOutput out;
  out.points = points;
  out.features = x.view({b, n, -1});
  const torch::Tensor g =
      torch::cat({out.features, std::get<0>(out.features.max(1, true)).expand_as(out.features),
                  out.features.mean(1, true).expand_as(out.features)},
                 2);
  out.offsets = offset_head->forward(g);
  out.seg_logits = seg_head->forward(g);
  const torch::Tensor prob = torch::softmax(out.seg_logits, -1);
  const torch::Tensor fg = prob.index({Slice(), Slice(), Slice(0, kNetJoints)});
  // Each point votes for its most likely joint only (a soft vote for every joint would pull each
  // joint towards the body's centre); while training every foreground point votes (the votes
  // train from the first step), at inference only the confident ones (vote_keep).
  torch::Tensor gate;
  {
    torch::NoGradGuard guard;
    const torch::Tensor arg = prob.argmax(-1);
    torch::Tensor keep = arg != kNetJoints;
    if (!is_training())
      keep = keep & (prob.select(2, kNetJoints) < cfg.vote_keep) &
             (std::get<0>(fg.max(-1)) > cfg.vote_keep);
    gate = torch::one_hot(arg.clamp_max(kNetJoints - 1), kNetJoints).to(points.dtype()) *
           keep.to(points.dtype()).unsqueeze(-1);
  }
  const torch::Tensor w = fg * gate;                // B x N x 15
  const torch::Tensor cand = points + out.offsets;  // B x N x 3
  const torch::Tensor mass = w.sum(1);              // B x 15
  out.voted_mask = (mass > cfg.vote_min_mass).detach();
  const torch::Tensor maskf = out.voted_mask.to(points.dtype()).unsqueeze(-1);
  out.voted = torch::einsum("bnj,bnc->bjc", {w, cand}) / (mass.unsqueeze(-1) + 1e-6) * maskf;
  // Refinement: joint tokens (vote or "missing") with the first point tokens.
  const int64_t t = cfg.point_tokens;
  torch::Tensor z = torch::cat(
      {joint_in(torch::cat({out.voted, 1 - maskf}, 2)) + joint_embed.unsqueeze(0),
       point_in(torch::cat(
           {out.features.index({Slice(), Slice(0, t)}), points.index({Slice(), Slice(0, t)})}, 2))},
      1);
  for (auto& blk : refine) z = blk(z);
  out.joints = out.voted + refine_out->forward(z.index({Slice(), Slice(0, kNetJoints)}));
  out.point_tokens = z.index({Slice(), Slice(kNetJoints, torch::indexing::None)});
  return out;
}

MrnOutput LidarHmrModuleImpl::mrn(const PrnOutput& prn) {
  const BodyTensors& body = *body_;
  const int top = static_cast<int>(level_sizes.size()) - 1;
  const int64_t b = prn.joints.size(0), d = cfg.token_dim;
  const torch::Tensor pose = prn.joints.reshape({b, 3 * kNetJoints});
  MrnOutput out;
  if (direct) {
    const torch::Tensor g =
        torch::cat({std::get<0>(prn.features.max(1)), prn.features.mean(1), pose}, 1);
    out.levels = coarsenLevels(body, direct->forward(g).view({b, body.num_vertices, 3}));
    return out;
  }
  torch::Tensor tokens = start_tokens(pose).view({b, level_sizes[top], d});
  if (level_embed[top].defined()) tokens = tokens + level_embed[top].unsqueeze(0);
  torch::Tensor pos = start_pos(pose).view({b, level_sizes[top], 3});
  torch::Tensor pts = mrn_points(prn.point_tokens);
  out.levels.resize(level_sizes.size());
  for (int l = top; l >= 0; --l) {
    const auto ul = static_cast<std::size_t>(l);
    const int64_t n = level_sizes[ul];
    if (attention_index[ul] >= 0) {
      const torch::Tensor z = level_attention[static_cast<std::size_t>(attention_index[ul])](
          torch::cat({tokens, pts}, 1));
      tokens = z.index({Slice(), Slice(0, n)});
      pts = z.index({Slice(), Slice(n, torch::indexing::None)});
    }
    tokens = level_gcn[ul](tokens, body.levels[ul].adjacency);
    pos = pos + decoder->forward(tokens);
    out.levels[ul] = pos;
    if (l > 0) {
      const auto& L = body.levels[ul];
      const torch::Tensor both =
          torch::stack({tokens + child0(tokens), tokens + child1(tokens)}, 2).view({b, 2 * n, d});
      tokens = both.index_select(1, L.parent * 2 + L.child_slot);
      pos = pos.index_select(1, L.parent);
      if (level_embed[ul - 1].defined()) tokens = tokens + level_embed[ul - 1].unsqueeze(0);
    }
  }
  return out;
}

}  // namespace hmr::net

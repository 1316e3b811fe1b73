// The differentiable body: skinning and MeshIK as torch layers (training; inference runs the solve
// layer's MeshIk).
#include <fmt/format.h>

#include <Eigen/Geometry>
#include <Eigen/SparseCore>
#include <cmath>
#include <nlohmann/json.hpp>
#include <set>

#include "hmr/core/error.h"
#include "network.h"

namespace hmr::net {

using torch::indexing::Slice;

namespace {

std::vector<torch::Tensor> unstackJoints(const torch::Tensor& t) {
  std::vector<torch::Tensor> v;
  for (int k = 0; k < kNumJoints; ++k) v.push_back(t.select(1, k));
  return v;
}

// Chain positions: P_0 = root, P_k = P_p + G_p (J_k - J_p).
std::vector<torch::Tensor> chain(const std::vector<int>& parents,
                                 const std::vector<torch::Tensor>& g, const torch::Tensor& j,
                                 const torch::Tensor& root) {
  std::vector<torch::Tensor> p(kNumJoints);
  for (int k = 0; k < kNumJoints; ++k) {
    const int q = parents[static_cast<std::size_t>(k)];
    p[static_cast<std::size_t>(k)] =
        q < 0 ? root
              : p[static_cast<std::size_t>(q)] +
                    torch::matmul(g[static_cast<std::size_t>(q)],
                                  (j.select(1, k) - j.select(1, q)).unsqueeze(-1))
                        .squeeze(-1);
  }
  return p;
}

torch::Tensor localFromGlobalT(const std::vector<int>& parents,
                               const std::vector<torch::Tensor>& g) {
  std::vector<torch::Tensor> l;
  for (int k = 0; k < kNumJoints; ++k) {
    const int q = parents[static_cast<std::size_t>(k)];
    l.push_back(q < 0 ? g[0]
                      : torch::matmul(g[static_cast<std::size_t>(q)].transpose(1, 2),
                                      g[static_cast<std::size_t>(k)]));
  }
  return torch::stack(l, 1);
}

// Betas and the posed root for fixed global rotations: linear least squares (ridge on betas).
void solveShape(const BodyTensors& body, const std::vector<torch::Tensor>& g,
                const torch::Tensor& mesh, double ridge_factor, torch::Tensor& betas,
                torch::Tensor& root) {
  const auto opt = mesh.options();
  const int64_t b = mesh.size(0), nb = body.num_betas;
  const torch::Tensor rows = body.shape_rows;
  const torch::Tensor vt = body.v_template.to(opt), sd = body.shapedirs.to(opt);
  const torch::Tensor jr = body.j_regressor.to(opt);
  const torch::Tensor ws = body.weights.to(opt).index_select(0, rows);
  const torch::Tensor x0 = vt.index_select(0, rows), ss = sd.index_select(0, rows);
  const torch::Tensor j0 = torch::matmul(jr, vt);                   // 24 x 3
  const torch::Tensor js = torch::einsum("jv,vck->jck", {jr, sd});  // 24 x 3 x nb
  std::vector<torch::Tensor> pc(kNumJoints), pb(kNumJoints);
  for (int k = 0; k < kNumJoints; ++k) {
    const int q = body.parents[static_cast<std::size_t>(k)];
    const auto uk = static_cast<std::size_t>(k);
    if (q < 0) {
      pc[uk] = j0[0].expand({b, 3});
      pb[uk] = js[0].expand({b, 3, nb});
    } else {
      const auto uq = static_cast<std::size_t>(q);
      pc[uk] = pc[uq] + torch::matmul(g[uq], (j0[k] - j0[q]).view({1, 3, 1})).squeeze(-1);
      pb[uk] = pb[uq] + torch::matmul(g[uq], js[k] - js[q]);
    }
  }
  const torch::Tensor gg = torch::stack(g, 1);  // B x 24 x 3 x 3
  const torch::Tensor pcs = torch::stack(pc, 1), pbs = torch::stack(pb, 1);
  const torch::Tensor gx = torch::einsum("bjcd,vd->bvjc", {gg, x0});
  const torch::Tensor gj = torch::einsum("bjcd,jd->bjc", {gg, j0});
  const torch::Tensor c =
      torch::einsum("vj,bvjc->bvc", {ws, gx}) - torch::einsum("vj,bjc->bvc", {ws, gj - pcs});
  const torch::Tensor gs = torch::einsum("bjcd,vdk->bvjck", {gg, ss});
  const torch::Tensor gjs = torch::einsum("bjcd,jdk->bjck", {gg, js});
  const torch::Tensor a = torch::einsum("vj,bvjck->bvck", {ws, gs}) -
                          torch::einsum("vj,bjck->bvck", {ws, gjs - pbs});  // B x ns x 3 x nb
  const int64_t ns = rows.size(0);
  const torch::Tensor eye = torch::eye(3, opt).view({1, 1, 3, 3}).expand({b, ns, 3, 3});
  const torch::Tensor m = torch::cat({a, eye}, 3).reshape({b, 3 * ns, nb + 3});
  const torch::Tensor r = (mesh.index_select(1, rows) - c).reshape({b, 3 * ns, 1});
  torch::Tensor ata = torch::matmul(m.transpose(1, 2), m);
  const torch::Tensor atb = torch::matmul(m.transpose(1, 2), r);
  const torch::Tensor diag = torch::diagonal(ata, 0, 1, 2).index({Slice(), Slice(0, nb)});
  const torch::Tensor ridge = (ridge_factor * diag.mean(1)).detach();  // B
  torch::Tensor reg = torch::zeros({b, nb + 3}, opt);
  reg.index_put_({Slice(), Slice(0, nb)}, ridge.unsqueeze(1).expand({b, nb}));
  ata = ata + torch::diag_embed(reg);
  const torch::Tensor u = torch::linalg_solve(ata, atb, true).squeeze(-1);
  betas = u.index({Slice(), Slice(0, nb)});
  root = u.index({Slice(), Slice(nb, nb + 3)}) + j0[0].unsqueeze(0) +
         torch::einsum("ck,bk->bc", {js[0], betas});
}

}  // namespace

IkOutput skin(const BodyTensors& body, const torch::Tensor& global, const torch::Tensor& betas,
              const torch::Tensor& root) {
  const auto opt = global.options();
  const int64_t b = global.size(0);
  torch::Tensor rest = body.v_template.to(opt).unsqueeze(0) +
                       torch::einsum("vck,bk->bvc", {body.shapedirs.to(opt), betas});
  const torch::Tensor j = torch::einsum("jv,bvc->bjc", {body.j_regressor.to(opt), rest});
  const std::vector<torch::Tensor> g = unstackJoints(global);
  IkOutput out;
  out.local = localFromGlobalT(body.parents, g);
  if (body.posedirs.defined()) {
    const torch::Tensor eye = torch::eye(3, opt);
    const torch::Tensor feat =
        (out.local.index({Slice(), Slice(1, torch::indexing::None)}) - eye).reshape({b, -1});
    rest = rest + torch::einsum("vck,bk->bvc", {body.posedirs.to(opt), feat});
  }
  const torch::Tensor p = torch::stack(chain(body.parents, g, j, root), 1);  // B x 24 x 3
  const torch::Tensor t = p - torch::matmul(global, j.unsqueeze(-1)).squeeze(-1);
  const torch::Tensor w = body.weights.to(opt);
  const torch::Tensor mv = torch::matmul(w, global.reshape({b, kNumJoints, 9})).view({b, -1, 3, 3});
  out.vertices = torch::matmul(mv, rest.unsqueeze(-1)).squeeze(-1) + torch::matmul(w, t);
  out.joints = p;
  out.global = global;
  out.betas = betas;
  out.root = root;
  return out;
}

IkOutput meshIk(const BodyTensors& body, const torch::Tensor& mesh, const IkSettings& s) {
  const auto opt = mesh.options();
  const int64_t b = mesh.size(0);
  check(mesh.size(1) == body.num_vertices, "meshIk: vertex count differs from the model's");
  const torch::Tensor vt = body.v_template.to(opt), sd = body.shapedirs.to(opt);
  const torch::Tensor jr = body.j_regressor.to(opt);
  torch::Tensor betas = torch::zeros({b, body.num_betas}, opt);
  const torch::Tensor eye = torch::eye(3, opt).unsqueeze(0).expand({b, 3, 3});
  std::vector<torch::Tensor> local(kNumJoints, eye), g(kNumJoints), rot(kNumJoints), tr(kNumJoints);
  torch::Tensor root = mesh.mean(1);
  for (int round = 0; round <= s.shape_rounds; ++round) {
    const torch::Tensor rest = vt.unsqueeze(0) + torch::einsum("vck,bk->bvc", {sd, betas});
    const torch::Tensor j = torch::einsum("jv,bvc->bjc", {jr, rest});
    for (int k = 0; k < kNumJoints; ++k) {
      const int q = body.parents[static_cast<std::size_t>(k)];
      const auto uk = static_cast<std::size_t>(k);
      g[uk] = q < 0 ? local[0] : torch::matmul(g[static_cast<std::size_t>(q)], local[uk]);
    }
    const std::vector<torch::Tensor> p = chain(body.parents, g, j, root);
    for (int k = 0; k < kNumJoints; ++k) {
      const auto uk = static_cast<std::size_t>(k);
      rot[uk] = g[uk];
      tr[uk] = p[uk] - torch::matmul(g[uk], j.select(1, k).unsqueeze(-1)).squeeze(-1);
    }
    for (int sweep = 0; sweep < s.pose_sweeps; ++sweep) {
      for (int k = 0; k < kNumJoints; ++k) {
        const auto uk = static_cast<std::size_t>(k);
        const int q = body.parents[uk];
        const torch::Tensor jk = j.select(1, k);
        const torch::Tensor& set = body.ik_sets[uk];
        if (set.size(0) == 0) {  // moves rigidly with its parent
          const auto uq = static_cast<std::size_t>(std::max(q, 0));
          g[uk] = q < 0 ? g[0] : g[uq];
          const torch::Tensor at =
              q < 0 ? root : torch::matmul(rot[uq], jk.unsqueeze(-1)).squeeze(-1) + tr[uq];
          rot[uk] = g[uk];
          tr[uk] = at - torch::matmul(g[uk], jk.unsqueeze(-1)).squeeze(-1);
          continue;
        }
        const torch::Tensor wrow = body.ik_weights[uk].to(opt);  // n x 24
        const torch::Tensor wk = wrow.select(1, k);
        const torch::Tensor x = rest.index_select(1, set), y = mesh.index_select(1, set);
        torch::Tensor dst = y;
        if (round > 0 || sweep > 0) {
          const torch::Tensor ra = torch::stack(rot, 1), ta = torch::stack(tr, 1);
          const torch::Tensor app = torch::einsum("bjcd,bnd->bnjc", {ra, x}) + ta.unsqueeze(1);
          torch::Tensor wo = wrow.clone();
          wo.select(1, k).zero_();
          dst = (y - torch::einsum("nj,bnjc->bnc", {wo, app})) / wk.view({1, -1, 1});
        }
        const torch::Tensor sw = wk.sum();
        const torch::Tensor ww = wk.view({1, -1, 1});
        const torch::Tensor ma = (ww * x).sum(1) / sw, mb = (ww * dst).sum(1) / sw;
        const torch::Tensor h =
            torch::einsum("n,bni,bnj->bij", {wk, x - ma.unsqueeze(1), dst - mb.unsqueeze(1)});
        g[uk] = procrustes(h);
        rot[uk] = g[uk];
        tr[uk] = mb - torch::matmul(g[uk], ma.unsqueeze(-1)).squeeze(-1);
        if (q < 0) root = torch::matmul(g[0], jk.unsqueeze(-1)).squeeze(-1) + tr[0];
      }
    }
    const torch::Tensor l = localFromGlobalT(body.parents, g);
    for (int k = 0; k < kNumJoints; ++k) local[static_cast<std::size_t>(k)] = l.select(1, k);
    if (round == s.shape_rounds) break;
    solveShape(body, g, mesh, s.shape_ridge, betas, root);
  }
  return skin(body, torch::stack(g, 1), betas, root);
}

}  // namespace hmr::net

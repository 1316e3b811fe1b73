// The training losses: the PRN's, the meshes' (every hierarchy level, normals, edges, MeshIK
// consistency) and the shape head's; a rank's share of them in data-parallel training.
#include <fmt/format.h>

#include <Eigen/Geometry>
#include <Eigen/SparseCore>
#include <cmath>
#include <nlohmann/json.hpp>
#include <set>

#include "hmr/core/error.h"
#include "network.h"

namespace hmr::net {

torch::Tensor BatchShare::mean(const torch::Tensor& x) const {
  return fraction == 1 ? x.mean() : x.mean() * fraction;
}

torch::Tensor BatchShare::ratio(const torch::Tensor& num, const torch::Tensor& den) const {
  return num / (total ? total(den.detach()) : den).clamp_min(1.0);
}

torch::Tensor prnLoss(const PrnOutput& out, const Targets& t, std::map<std::string, double>& terms,
                      const BatchShare& share) {
  const torch::Tensor lj = share.mean((out.joints - t.joints15).norm(2, -1));
  const torch::Tensor maskf = out.voted_mask.to(lj.dtype());
  const torch::Tensor lv =
      share.ratio(((out.voted - t.joints15).norm(2, -1) * maskf).sum(), maskf.sum());
  torch::Tensor label, fg;
  {
    torch::NoGradGuard guard;
    auto [dist, nearest] = torch::cdist(t.points, t.joints15).min(-1);
    label = torch::where(dist < 0.25, nearest, torch::full_like(nearest, kNetJoints));
    fg = (label < kNetJoints).to(lj.dtype());
  }
  const torch::Tensor lq_mean = torch::nn::functional::cross_entropy(
      out.seg_logits.reshape({-1, kNetJoints + 1}), label.reshape({-1}));
  const torch::Tensor lq = share.fraction == 1 ? lq_mean : lq_mean * share.fraction;
  const torch::Tensor target = torch::gather(
      t.joints15, 1, label.clamp_max(kNetJoints - 1).unsqueeze(-1).expand({-1, -1, 3}));
  const torch::Tensor lmu =
      share.ratio(((t.points + out.offsets - target).norm(2, -1) * fg).sum(), fg.sum());
  terms["joints"] = lj.item<double>();
  terms["votes"] = lv.item<double>();
  terms["seg"] = lq.item<double>();
  terms["offsets"] = lmu.item<double>();
  return lj + lv + lq + lmu;
}

namespace {

torch::Tensor l1Vertices(const torch::Tensor& a, const torch::Tensor& b) {
  return (a - b).abs().sum(-1).mean();
}

torch::Tensor edgeLengths(const torch::Tensor& v, const torch::Tensor& edges) {
  return (v.index_select(1, edges.select(1, 0)) - v.index_select(1, edges.select(1, 1)))
      .norm(2, -1);
}

// L_F of Pose2Mesh / the reference: L1 vertices + L1 joints + 0.1 normals + 20 edges.
torch::Tensor finalMeshLoss(const BodyTensors& body, const torch::Tensor& v,
                            const torch::Tensor& joints, const Targets& t,
                            const std::string& prefix, std::map<std::string, double>& terms) {
  const auto& L = body.levels[0];
  const torch::Tensor lv = l1Vertices(v, t.vertices);
  const torch::Tensor lj = l1Vertices(joints, t.joints24);
  const torch::Tensor f0 = L.faces.select(1, 0), f1 = L.faces.select(1, 1),
                      f2 = L.faces.select(1, 2);
  torch::Tensor n;
  {
    torch::NoGradGuard guard;
    const torch::Tensor g0 = t.vertices.index_select(1, f0);
    n = torch::nn::functional::normalize(
        torch::cross(t.vertices.index_select(1, f1) - g0, t.vertices.index_select(1, f2) - g0, -1),
        torch::nn::functional::NormalizeFuncOptions().dim(-1));
  }
  const auto unit = [](const torch::Tensor& e) {
    return torch::nn::functional::normalize(e,
                                            torch::nn::functional::NormalizeFuncOptions().dim(-1));
  };
  const torch::Tensor p0 = v.index_select(1, f0), p1 = v.index_select(1, f1),
                      p2 = v.index_select(1, f2);
  const torch::Tensor ln = ((unit(p1 - p0) * n).sum(-1).abs() + (unit(p2 - p0) * n).sum(-1).abs() +
                            (unit(p2 - p1) * n).sum(-1).abs())
                               .mean() /
                           3;
  const torch::Tensor le =
      (edgeLengths(v, L.edges) - edgeLengths(t.vertices, L.edges)).abs().mean();
  terms[prefix + "vertices"] = lv.item<double>();
  terms[prefix + "mesh_joints"] = lj.item<double>();
  terms[prefix + "normals"] = ln.item<double>();
  terms[prefix + "edges"] = le.item<double>();
  return lv + lj + 0.1 * ln + 20 * le;
}

}  // namespace

torch::Tensor meshLoss(const BodyTensors& body, const MrnOutput& mrn, const IkOutput& ik,
                       const Targets& t, std::map<std::string, double>& terms,
                       const BatchShare& share) {
  const std::vector<torch::Tensor> gt = coarsenLevels(body, t.vertices);
  torch::Tensor inter = torch::zeros({}, t.vertices.options());
  for (std::size_t l = 1; l < gt.size(); ++l) inter = inter + l1Vertices(mrn.levels[l], gt[l]);
  terms["levels"] = inter.item<double>();
  const torch::Tensor mesh_joints =
      torch::einsum("jv,bvc->bjc", {body.j_regressor.to(t.vertices.dtype()), mrn.levels[0]});
  torch::Tensor loss = inter + finalMeshLoss(body, mrn.levels[0], mesh_joints, t, "mrn_", terms);
  const torch::Tensor consistency = (mrn.levels[0] - ik.vertices).pow(2).sum(-1).mean();
  terms["ik_consistency"] = consistency.item<double>();
  loss = loss + consistency + finalMeshLoss(body, ik.vertices, ik.joints, t, "ik_", terms);
  if (share.fraction == 1) return loss;
  // Every term is a mean over the samples: this rank's share of the batch's.
  for (const char* k :
       {"levels", "ik_consistency", "mrn_vertices", "mrn_mesh_joints", "mrn_normals", "mrn_edges",
        "ik_vertices", "ik_mesh_joints", "ik_normals", "ik_edges"})
    terms[k] *= share.fraction;
  return loss * share.fraction;
}

torch::Tensor restShapeError(const BodyTensors& body, const torch::Tensor& betas,
                             const torch::Tensor& truth) {
  const torch::Tensor sd = body.shapedirs.index_select(0, body.shape_rows).to(betas.dtype());
  return (torch::einsum("vck,bk->bvc", {sd, betas - truth}).pow(2).sum(-1) + 1e-12).sqrt().mean();
}

torch::Tensor restShapeEdgeError(const BodyTensors& body, const torch::Tensor& betas,
                                 const torch::Tensor& truth) {
  const auto opt = betas.options();
  const torch::Tensor sd = body.shapedirs.to(opt), vt = body.v_template.to(opt).unsqueeze(0);
  const torch::Tensor& edges = body.levels[0].edges;
  const torch::Tensor l = edgeLengths(vt + torch::einsum("vck,bk->bvc", {sd, betas}), edges);
  const torch::Tensor l_gt = edgeLengths(vt + torch::einsum("vck,bk->bvc", {sd, truth}), edges);
  return ((l - l_gt).abs() / l_gt.clamp_min(1e-6)).mean();
}

}  // namespace hmr::net

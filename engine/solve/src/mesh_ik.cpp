#include "hmr/solve/mesh_ik.h"

#include <fmt/format.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

#include "hmr/body/rotation.h"
#include "hmr/core/error.h"
#include "hmr/core/procrustes.h"
#include "hmr/io/json_file.h"

namespace hmr {
namespace {

using Affine34 = Eigen::Matrix<double, 3, 4>;
using SparseRow = Eigen::SparseMatrix<double, Eigen::RowMajor>;

Eigen::Vector3d apply(const Affine34& t, const Eigen::Vector3d& x) {
  return t.leftCols<3>() * x + t.col(3);
}

}  // namespace

std::string MeshIkOptions::Check() const {
  return OptionCheck()
      .require(weight_threshold > 0 && weight_threshold <= 1, "weight_threshold", "lie in (0, 1]",
               weight_threshold)
      .require(min_vertices >= 3, "min_vertices", "be >= 3", min_vertices)
      .require(pose_sweeps >= 1, "pose_sweeps", "be >= 1", pose_sweeps)
      .require(shape_rounds >= 0, "shape_rounds", "be >= 0", shape_rounds)
      .require(polish_iterations >= 0, "polish_iterations", "be >= 0", polish_iterations)
      .require(polish_vertices_per_joint >= 0, "polish_vertices_per_joint", "be >= 0",
               polish_vertices_per_joint)
      .require(shape_ridge >= 0, "shape_ridge", "be >= 0", shape_ridge)
      .require(vertex_sigma_m > 0, "vertex_sigma_m", "be > 0", vertex_sigma_m)
      .require(joint_sigma_m > 0, "joint_sigma_m", "be > 0", joint_sigma_m)
      .require(polish_shape_weight >= 0, "polish_shape_weight", "be >= 0", polish_shape_weight)
      .require(polish_pose_weight >= 0, "polish_pose_weight", "be >= 0", polish_pose_weight)
      .problem();
}

const JsonFields<MeshIkOptions>& meshIkOptionsFields() {
  static const JsonFields<MeshIkOptions> fields =
      JsonFields<MeshIkOptions>()
          .add("weight_threshold", &MeshIkOptions::weight_threshold)
          .add("min_vertices", &MeshIkOptions::min_vertices)
          .add("pose_sweeps", &MeshIkOptions::pose_sweeps)
          .add("shape_rounds", &MeshIkOptions::shape_rounds)
          .add("polish_iterations", &MeshIkOptions::polish_iterations)
          .add("polish_vertices_per_joint", &MeshIkOptions::polish_vertices_per_joint)
          .add("shape_ridge", &MeshIkOptions::shape_ridge)
          .add("vertex_sigma_m", &MeshIkOptions::vertex_sigma_m)
          .add("joint_sigma_m", &MeshIkOptions::joint_sigma_m)
          .add("polish_shape_weight", &MeshIkOptions::polish_shape_weight)
          .add("polish_pose_weight", &MeshIkOptions::polish_pose_weight);
  return fields;
}

nlohmann::json toJson(const MeshIkOptions& options) {
  nlohmann::json j;
  meshIkOptionsFields().write(options, j);
  return j;
}

MeshIkOptions meshIkOptionsFromJson(const nlohmann::json& json, const std::string& what) {
  return readOptionsJson(meshIkOptionsFields(), json, what);
}

MeshIk::MeshIk(const BodyModel& model, MeshIkOptions options)
    : MeshIk(std::make_shared<const BodyModel>(model), options) {}

MeshIk::MeshIk(std::shared_ptr<const BodyModel> model, MeshIkOptions options)
    : owned_(std::move(model)), model_(*owned_), options_(options) {
  requireValid(options_.Check(), "MeshIK options");
  const SparseRow& w = model_.data().weights;
  for (int k = 0; k < kNumJoints; ++k) {
    for (const double threshold : {options_.weight_threshold, 0.6, 0.4, 0.2}) {
      auto& set = sets_[static_cast<std::size_t>(k)];
      set.clear();
      for (Eigen::Index i = 0; i < w.rows(); ++i) {
        if (w.coeff(i, k) > threshold) set.push_back(static_cast<int>(i));
      }
      if (static_cast<int>(set.size()) >= options_.min_vertices) break;
    }
  }
  std::vector<bool> chosen(static_cast<std::size_t>(model_.numVertices()), false);
  for (const auto& set : sets_) {
    const std::size_t n = set.size(),
                      take = std::min<std::size_t>(
                          n, static_cast<std::size_t>(options_.polish_vertices_per_joint));
    for (std::size_t q = 0; q < take; ++q)
      chosen[static_cast<std::size_t>(set[q * n / take])] = true;
  }
  for (std::size_t i = 0; i < chosen.size(); ++i) {
    if (chosen[i]) polish_vertices_.push_back(static_cast<int>(i));
  }
}

void MeshIk::solveShape(const std::array<Eigen::Matrix3d, kNumJoints>& global, const Points3& mesh,
                        Eigen::VectorXd& betas, Eigen::Vector3d& root) const {
  // With the rotations fixed the mesh is linear in (betas, t): one Gauss-Newton step on those
  // columns of the linearization is the exact least-squares solution.
  const int nb = model_.numBetas();
  BodyParams p;
  p.betas = betas;
  const JointRotations local = localFromGlobal(model_.data().parents, global);
  for (int k = 0; k < kNumJoints; ++k)
    p.pose.row(k) = matrixToAxisAngle(local[static_cast<std::size_t>(k)]).transpose();
  p.transl = root - model_.restJoints(betas).row(0).transpose();
  LbsLinearization lin(model_);
  lin.setState(p);
  const int m = nb + 3;
  Eigen::Matrix<double, 3, Eigen::Dynamic> jac(3, lin.numParams());
  Eigen::MatrixXd ata = Eigen::MatrixXd::Zero(m, m);
  Eigen::VectorXd atb = Eigen::VectorXd::Zero(m);
  for (int i = 0; i < model_.numVertices(); i += 16) {  // 431 vertices are plenty for 13 unknowns
    const Eigen::Vector3d r = mesh.row(i).transpose() - lin.vertex(i, jac, nullptr, false);
    const auto j = jac.rightCols(m);
    ata.noalias() += j.transpose() * j;
    atb.noalias() += j.transpose() * r;
  }
  // Ridge towards betas = 0.
  const double ridge = options_.shape_ridge * ata.diagonal().head(nb).mean();
  ata.diagonal().head(nb).array() += ridge;
  atb.head(nb) -= ridge * betas;
  const Eigen::VectorXd step = ata.ldlt().solve(atb);
  betas += step.head(nb);
  root = p.transl + step.tail<3>() + model_.restJoints(betas).row(0).transpose();
}

MeshIkResult MeshIk::solve(const Points3& mesh, const Eigen::VectorXd* betas,
                           const KeypointSet* joints, const Eigen::VectorXd* shape_mean) const {
  checkInputs(mesh, joints);
  const BodyModelData& d = model_.data();
  const SparseRow& w = d.weights;
  BodyParams params;
  params.betas = Eigen::VectorXd::Zero(model_.numBetas());
  if (betas != nullptr)
    params.betas.head(std::min<Eigen::Index>(betas->size(), model_.numBetas())) =
        betas->head(std::min<Eigen::Index>(betas->size(), model_.numBetas()));
  std::array<Eigen::Matrix3d, kNumJoints> local, global;
  local.fill(Eigen::Matrix3d::Identity());
  std::array<Affine34, kNumJoints> t;
  std::array<Eigen::Vector3d, kNumJoints> posed;
  thread_local std::vector<Eigen::Vector3d> src, dst;  // rest points and targets of one joint
  thread_local std::vector<double> wts;
  Eigen::Vector3d root = mesh.colwise().mean().transpose();  // the root joint's position

  for (int round = 0; round <= options_.shape_rounds; ++round) {
    const Points3 rest = model_.shapedVertices(params.betas);
    const JointPositions j = model_.restJoints(params.betas);
    // Start every sweep from the current transforms.
    for (int k = 0; k < kNumJoints; ++k) {
      const int p = d.parents[static_cast<std::size_t>(k)];
      const auto uk = static_cast<std::size_t>(k);
      global[uk] =
          p < 0 ? local[0] : Eigen::Matrix3d(global[static_cast<std::size_t>(p)] * local[uk]);
      posed[uk] = p < 0 ? root
                        : Eigen::Vector3d(global[static_cast<std::size_t>(p)] *
                                              (j.row(k) - j.row(p)).transpose() +
                                          posed[static_cast<std::size_t>(p)]);
      t[uk] << global[uk], posed[uk] - global[uk] * j.row(k).transpose();
    }
    for (int sweep = 0; sweep < options_.pose_sweeps; ++sweep) {
      for (int k = 0; k < kNumJoints; ++k) {
        const auto uk = static_cast<std::size_t>(k);
        const int p = d.parents[uk];
        const Eigen::Vector3d jk = j.row(k).transpose();
        const auto& set = sets_[uk];
        if (set.empty()) {  // moves rigidly with its parent
          global[uk] = p < 0 ? global[0] : global[static_cast<std::size_t>(p)];
          const Eigen::Vector3d at =
              p < 0 ? Eigen::Vector3d(root) : apply(t[static_cast<std::size_t>(p)], jk);
          t[uk] << global[uk], at - global[uk] * jk;
          continue;
        }
        // Targets with the other joints' share removed. The first sweep of the first round has
        // no transforms to remove yet: the plain Procrustes solve of the paper.
        const bool remove = round > 0 || sweep > 0;
        Eigen::Vector3d ma = Eigen::Vector3d::Zero(), mb = Eigen::Vector3d::Zero();
        double sw = 0;
        src.clear();
        dst.clear();
        wts.clear();
        for (const int i : set) {
          const Eigen::Vector3d x = rest.row(i).transpose();
          Eigen::Vector3d others = Eigen::Vector3d::Zero();
          double wk = 0;
          for (SparseRow::InnerIterator it(w, i); it; ++it) {
            if (it.col() == k) {
              wk = it.value();
            } else if (remove) {
              others += it.value() * apply(t[static_cast<std::size_t>(it.col())], x);
            }
          }
          const Eigen::Vector3d y = mesh.row(i).transpose();
          src.push_back(x);
          dst.push_back(remove ? Eigen::Vector3d((y - others) / wk) : y);
          wts.push_back(wk);
          ma += wk * x;
          mb += wk * dst.back();
          sw += wk;
        }
        ma /= sw;
        mb /= sw;
        // A free rigid fit (rotation about the centroids): the rotation does not depend on where
        // the joint is, so wrong bone lengths (an unknown shape) do not bias it.
        Eigen::Matrix3d h = Eigen::Matrix3d::Zero();
        for (std::size_t q = 0; q < src.size(); ++q)
          h += wts[q] * (src[q] - ma) * (dst[q] - mb).transpose();
        global[uk] = procrustesRotation(h);
        t[uk] << global[uk], mb - global[uk] * ma;
        if (p < 0) root = apply(t[0], jk);
      }
    }
    local = localFromGlobal(d.parents, global);
    if (round == options_.shape_rounds) break;
    // Shape and translation: with the rotations fixed, the posed mesh is linear in (betas, t):
    //   v_i = sum_j w_ij [R_j (x_i(b) - J_j(b)) + P_j(b)] + t,  P_j = P_parent + R_parent (J_j -
    //   J_parent),
    // so one linear least-squares solve gives them (the free fits above would explain a shape
    // change as motion; the chain cannot).
    solveShape(global, mesh, params.betas, root);
  }
  for (int k = 0; k < kNumJoints; ++k)
    params.pose.row(k) = matrixToAxisAngle(local[static_cast<std::size_t>(k)]).transpose();
  params.transl = root - model_.restJoints(params.betas).row(0).transpose();
  return finish(mesh, polish(mesh, params, joints, shape_mean));
}

MeshIkResult MeshIk::refine(const Points3& mesh, const BodyParams& start, const KeypointSet* joints,
                            const Eigen::VectorXd* shape_mean) const {
  checkInputs(mesh, joints);
  return finish(mesh, polish(mesh, start, joints, shape_mean));
}

MeshIkResult MeshIk::finish(const Points3& mesh, const BodyParams& params) const {
  MeshIkResult result;
  result.params = params;
  result.vertices = model_.forward(params).vertices;
  result.rms_error_m = std::sqrt((result.vertices - mesh).rowwise().squaredNorm().mean());
  return result;
}

void MeshIk::checkInputs(const Points3& mesh, const KeypointSet* joints) const {
  const int v = model_.numVertices();
  if (mesh.rows() != v)
    throw InputError(fmt::format("MeshIK: mesh has {} vertices, the model {}", mesh.rows(), v));
  if (!mesh.allFinite()) throw InputError("MeshIK: mesh holds non-finite coordinates");
  if (joints != nullptr) {
    for (int k = 0; k < kNumJoints; ++k) {
      const double wk = joints->weight[static_cast<std::size_t>(k)];
      if (!std::isfinite(wk) || wk < 0 || (wk > 0 && !joints->positions.row(k).allFinite()))
        throw InputError(fmt::format("MeshIK: given joint {} is not finite", k));
    }
  }
}

BodyParams MeshIk::polish(const Points3& mesh, BodyParams params, const KeypointSet* joints,
                          const Eigen::VectorXd* shape_mean) const {
  if (options_.polish_iterations > 0) {
    Eigen::VectorXd mean = Eigen::VectorXd::Zero(model_.numBetas());
    if (shape_mean != nullptr) {
      if (shape_mean->size() != mean.size() || !shape_mean->allFinite())
        throw InputError(fmt::format("MeshIK: the shape mean needs {} finite betas", mean.size()));
      mean = *shape_mean;
    }
    // Levenberg-Marquardt: on a network's mesh (not one the model can produce) plain
    // Gauss-Newton steps overshoot.
    LbsLinearization lin(model_);
    const int n = lin.numParams(), nb = model_.numBetas();
    Eigen::Matrix<double, 3, Eigen::Dynamic> jac(3, n);
    std::vector<int> active;
    const double wv = 1 / (options_.vertex_sigma_m * options_.vertex_sigma_m),
                 wj = 1 / (options_.joint_sigma_m * options_.joint_sigma_m),
                 ws = options_.polish_shape_weight * options_.polish_shape_weight,
                 wp = options_.polish_pose_weight * options_.polish_pose_weight;
    Eigen::MatrixXd jtj(n, n);
    Eigen::VectorXd jtr(n);
    // The cost at `p`; with `normal` also the normal equations there.
    const auto evaluate = [&](const BodyParams& p, bool normal) {
      lin.setState(p);
      if (normal) {
        jtj.setZero();
        jtr.setZero();
      }
      double cost = ws * (p.betas - mean).squaredNorm();
      for (const int i : polish_vertices_) {
        const Eigen::Vector3d r = mesh.row(i).transpose() - lin.vertex(i, jac, &active);
        cost += wv * r.squaredNorm();
        if (normal) lin.accumulate(jac, active, r, wv, jtj, jtr);
      }
      if (joints != nullptr) {
        for (int k = 0; k < kNumJoints; ++k) {
          const double wk = joints->weight[static_cast<std::size_t>(k)];
          if (wk <= 0) continue;
          const Eigen::Vector3d r =
              joints->positions.row(k).transpose() - lin.joint(k, jac, &active);
          cost += wj * wk * r.squaredNorm();
          if (normal) lin.accumulate(jac, active, r, wj * wk, jtj, jtr);
        }
      }
      if (wp > 0) {
        for (int k = 1; k < kNumJoints; ++k) {
          const Eigen::Vector3d theta = p.pose.row(k).transpose();
          cost += wp * theta.squaredNorm();
          if (!normal) continue;
          // dtheta_k depends on joint k's own increment only (lbs_jacobian.h); the 3 x 3 block
          // is on the diagonal, so adding it whole keeps the lower triangle right.
          const Eigen::Matrix3d j = lin.localRotationJacobian(k, theta);
          jtj.block<3, 3>(3 * k, 3 * k) += wp * j.transpose() * j;
          jtr.segment<3>(3 * k) -= wp * j.transpose() * theta;
        }
      }
      return cost;
    };
    double cost = evaluate(params, true), damping = 1e-4;
    for (int it = 0; it < options_.polish_iterations; ++it) {
      Eigen::MatrixXd a = jtj;
      Eigen::VectorXd g = jtr;
      a.triangularView<Eigen::StrictlyUpper>() = a.transpose();
      a.diagonal().segment(72, nb).array() += ws;
      g.segment(72, nb) -= ws * (params.betas - mean);
      if (options_.shape_rounds == 0 &&
          shape_mean == nullptr) {  // the shape is given: freeze the betas
        a.block(72, 0, nb, n).setZero();
        a.block(0, 72, n, nb).setZero();
        a.block(72, 72, nb, nb).setIdentity();
        g.segment(72, nb).setZero();
      }
      const double floor = 1e-9 * a.diagonal().mean();
      a.diagonal().array() = (1 + damping) * a.diagonal().array() + floor;
      const Eigen::VectorXd step = a.ldlt().solve(g);
      const BodyParams next = lin.retract(params, step);
      const double next_cost = evaluate(next, false);
      if (next_cost < cost) {
        params = next;
        cost = evaluate(params, true);
        damping = std::max(1e-9, damping / 3);
        if (step.lpNorm<Eigen::Infinity>() < 1e-7) break;  // converged
      } else {
        damping *= 4;
      }
    }
  }
  return params;
}

std::vector<MeshIkResult> MeshIk::solve(const std::vector<Points3>& meshes,
                                        Executor* executor) const {
  std::vector<MeshIkResult> out(meshes.size());
  executorOr(executor).parallelFor(meshes.size(),
                                   [&](std::size_t i) { out[i] = solve(meshes[i]); });
  return out;
}

}  // namespace hmr

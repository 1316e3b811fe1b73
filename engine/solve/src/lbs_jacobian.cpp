#include "hmr/solve/lbs_jacobian.h"

#include <Eigen/Geometry>
#include <algorithm>

#include "hmr/body/rotation.h"

namespace hmr {
namespace {

Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d s;
  s << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return s;
}

}  // namespace

LbsLinearization::LbsLinearization(const BodyModel& model) : model_(model), nb_(model.numBetas()) {
  for (int k = 0; k < kNumJoints; ++k) {
    for (int a = k; a >= 0; a = model.data().parents[static_cast<std::size_t>(a)])
      ancestors_[static_cast<std::size_t>(k)].push_back(a);
    // Proper ancestors, ascending: the joint's non-zero rotation columns, as accumulate() wants.
    auto& chain = chain_[static_cast<std::size_t>(k)];
    chain.assign(ancestors_[static_cast<std::size_t>(k)].begin() + 1,
                 ancestors_[static_cast<std::size_t>(k)].end());
    std::sort(chain.begin(), chain.end());
  }
  for (int k = 0; k < kNumJoints; ++k)
    joint_dirs_[static_cast<std::size_t>(k)] = model.jointShapeDirs().middleRows(3 * k, 3);
}

void LbsLinearization::setState(const BodyParams& params) {
  betas_ = Eigen::VectorXd::Zero(nb_);
  betas_.head(std::min<Eigen::Index>(nb_, params.betas.size())) =
      params.betas.head(std::min<Eigen::Index>(nb_, params.betas.size()));
  const JointPositions j = model_.restJoints(params.betas);
  const auto& parents = model_.data().parents;
  for (int k = 0; k < kNumJoints; ++k) {
    const auto uk = static_cast<std::size_t>(k);
    const int p = parents[uk];
    const Eigen::Matrix3d local = axisAngleToMatrix(params.pose.row(k).transpose());
    if (p < 0) {
      global_[uk] = local;
      posed_[uk] = j.row(0).transpose() + params.transl;
      dposed_[uk] = joint_dirs_[uk];
    } else {
      const auto up = static_cast<std::size_t>(p);
      global_[uk] = global_[up] * local;
      posed_[uk] = posed_[up] + global_[up] * (j.row(k) - j.row(p)).transpose();
      dposed_[uk] = dposed_[up] + global_[up] * (joint_dirs_[uk] - joint_dirs_[up]);
    }
    skin_[uk] << global_[uk], posed_[uk] - global_[uk] * j.row(k).transpose();
    rdj_[uk] = global_[uk] * joint_dirs_[uk];
  }
}

Eigen::Vector3d LbsLinearization::vertex(int i, Eigen::Matrix<double, 3, Eigen::Dynamic>& jac,
                                         std::vector<int>* active, bool rotations) const {
  jac.setZero(3, numParams());
  if (active != nullptr) active->clear();
  const auto& d = model_.data();
  // The rest position of this vertex only (solvers touch a few hundred vertices).
  Eigen::Vector3d x = d.v_template.row(i).transpose();
  for (int b = 0; b < nb_; ++b)
    x += betas_[b] * Eigen::Vector3d(d.shapedirs(3 * i, b), d.shapedirs(3 * i + 1, b),
                                     d.shapedirs(3 * i + 2, b));
  Eigen::Vector3d v = Eigen::Vector3d::Zero();
  std::array<Eigen::Vector3d, kNumJoints> u;
  std::array<bool, kNumJoints> touched{};
  for (Eigen::SparseMatrix<double, Eigen::RowMajor>::InnerIterator it(d.weights, i); it; ++it) {
    const auto uj = static_cast<std::size_t>(it.col());
    const double w = it.value();
    const Eigen::Vector3d tx = skin_[uj].leftCols<3>() * x + skin_[uj].col(3);
    v += w * tx;
    for (const int a : ancestors_[uj]) {
      if (!rotations) break;
      const auto ua = static_cast<std::size_t>(a);
      if (!touched[ua]) {
        u[ua].setZero();
        touched[ua] = true;
      }
      u[ua] += w * (tx - posed_[ua]);
    }
    const Eigen::Matrix3d wr = w * global_[uj];
    for (int b = 0; b < nb_; ++b) {  // small fixed-size products, by column
      const Eigen::Vector3d s(d.shapedirs(3 * i, b), d.shapedirs(3 * i + 1, b),
                              d.shapedirs(3 * i + 2, b));
      jac.col(72 + b) += wr * s + w * (dposed_[uj].col(b) - rdj_[uj].col(b));
    }
  }
  for (int k = 0; k < kNumJoints; ++k) {
    if (!touched[static_cast<std::size_t>(k)]) continue;
    jac.middleCols<3>(3 * k) = -skew(u[static_cast<std::size_t>(k)]);
    if (active != nullptr) active->push_back(k);
  }
  jac.rightCols<3>().setIdentity();
  return v;
}

Eigen::Matrix3d LbsLinearization::localRotationJacobian(int k, const Eigen::Vector3d& w) const {
  // local' = exp(G_parent^T d) local, so d omega = J_l^-1(omega) G_parent^T d.
  const double theta = w.norm();
  const Eigen::Matrix3d s = skew(w);
  Eigen::Matrix3d jl_inv = Eigen::Matrix3d::Identity() - 0.5 * s;
  if (theta > 1e-6) {
    jl_inv +=
        (1.0 / (theta * theta) - (1 + std::cos(theta)) / (2 * theta * std::sin(theta))) * s * s;
  } else {
    jl_inv += s * s / 12.0;
  }
  const int p = model_.data().parents[static_cast<std::size_t>(k)];
  return p < 0 ? jl_inv
               : Eigen::Matrix3d(jl_inv * global_[static_cast<std::size_t>(p)].transpose());
}

void LbsLinearization::accumulate(const Eigen::Matrix<double, 3, Eigen::Dynamic>& jac,
                                  const std::vector<int>& active, const Eigen::Vector3d& r,
                                  double weight, Eigen::MatrixXd& jtj, Eigen::VectorXd& jtr) const {
  // Gather the non-zero columns, update the small dense block, scatter back.
  thread_local std::vector<int> cols;
  cols.clear();
  for (const int k : active) cols.insert(cols.end(), {3 * k, 3 * k + 1, 3 * k + 2});
  for (int c = 72; c < numParams(); ++c) cols.push_back(c);
  const auto m = static_cast<Eigen::Index>(cols.size());
  thread_local Eigen::Matrix<double, 3, Eigen::Dynamic> compact;
  compact.resize(3, m);
  for (Eigen::Index c = 0; c < m; ++c) compact.col(c) = jac.col(cols[static_cast<std::size_t>(c)]);
  // Small products by hand: Eigen's general kernels cost more than the arithmetic here.
  for (Eigen::Index a = 0; a < m; ++a) {
    const auto ca = cols[static_cast<std::size_t>(a)];
    const double j0 = compact(0, a), j1 = compact(1, a), j2 = compact(2, a);
    jtr[ca] += weight * (j0 * r[0] + j1 * r[1] + j2 * r[2]);
    double* column = jtj.data() + static_cast<Eigen::Index>(ca) * jtj.rows();
    for (Eigen::Index b = a; b < m; ++b) {  // columns are ascending: this fills the lower triangle
      column[cols[static_cast<std::size_t>(b)]] +=
          weight * (j0 * compact(0, b) + j1 * compact(1, b) + j2 * compact(2, b));
    }
  }
}

Eigen::Vector3d LbsLinearization::joint(int k, Eigen::Matrix<double, 3, Eigen::Dynamic>& jac,
                                        std::vector<int>* active) const {
  jac.setZero(3, numParams());
  const auto uk = static_cast<std::size_t>(k);
  if (active != nullptr) *active = chain_[uk];
  for (const int a : ancestors_[uk]) {
    if (a != k) jac.middleCols<3>(3 * a) = -skew(posed_[uk] - posed_[static_cast<std::size_t>(a)]);
  }
  jac.middleCols(72, nb_) = dposed_[uk];
  jac.rightCols<3>().setIdentity();
  return posed_[uk];
}

BodyParams LbsLinearization::retract(const BodyParams& params, const Eigen::VectorXd& step) const {
  BodyParams out = params;
  const auto& parents = model_.data().parents;
  std::array<Eigen::Matrix3d, kNumJoints> global, updated;
  for (int k = 0; k < kNumJoints; ++k) {
    const auto uk = static_cast<std::size_t>(k);
    const int p = parents[uk];
    const Eigen::Matrix3d local = axisAngleToMatrix(params.pose.row(k).transpose());
    global[uk] = p < 0 ? local : Eigen::Matrix3d(global[static_cast<std::size_t>(p)] * local);
  }
  for (int k = 0; k < kNumJoints; ++k) {
    const auto uk = static_cast<std::size_t>(k);
    Eigen::Vector3d total = Eigen::Vector3d::Zero();
    for (const int a : ancestors_[uk]) total += step.segment<3>(3 * a);
    updated[uk] = axisAngleToMatrix(total) * global[uk];
  }
  const JointRotations local = localFromGlobal(parents, updated);
  for (int k = 0; k < kNumJoints; ++k)
    out.pose.row(k) = matrixToAxisAngle(local[static_cast<std::size_t>(k)]).transpose();
  out.betas = params.betas + step.segment(72, nb_);
  // The root joint moves with the shape (P_0 = J_0(b) + t): keep the solved P_0 exact.
  out.transl = params.transl + step.tail<3>();
  return out;
}

}  // namespace hmr

#include "hmr/body/body_model.h"

#include <fmt/format.h>

#include <cmath>

#include "hmr/body/rotation.h"
#include "hmr/core/error.h"

namespace hmr {

const std::array<const char*, kNumJoints> kSmplJointNames = {
    "pelvis",     "left_hip",    "right_hip",    "spine1",      "left_knee",     "right_knee",
    "spine2",     "left_ankle",  "right_ankle",  "spine3",      "left_foot",     "right_foot",
    "neck",       "left_collar", "right_collar", "head",        "left_shoulder", "right_shoulder",
    "left_elbow", "right_elbow", "left_wrist",   "right_wrist", "left_hand",     "right_hand"};

namespace {

void validate(const BodyModelData& d) {
  const std::string who = d.name.empty() ? std::string("body model") : d.name;
  auto fail = [&](const std::string& field, const std::string& why) {
    throw InputError(fmt::format("{}: field '{}' {}", who, field, why));
  };
  const Eigen::Index v = d.v_template.rows();
  if (v < 4) fail("v_template", "has fewer than 4 vertices");
  if (!d.v_template.allFinite()) fail("v_template", "holds non-finite values");
  if (d.faces.rows() == 0) fail("f", "is empty");
  if (d.faces.minCoeff() < 0 || d.faces.maxCoeff() >= v)
    fail("f", "has vertex indices outside [0, V)");
  if (d.shapedirs.rows() != 3 * v)
    fail("shapedirs", fmt::format("has {} rows, expected 3 V = {}", d.shapedirs.rows(), 3 * v));
  if (!d.shapedirs.allFinite()) fail("shapedirs", "holds non-finite values");
  if (d.posedirs.size() > 0 && (d.posedirs.rows() != 3 * v || d.posedirs.cols() != 207)) {
    fail("posedirs",
         fmt::format("is {} x {}, expected {} x 207", d.posedirs.rows(), d.posedirs.cols(), 3 * v));
  }
  if (d.j_regressor.rows() != kNumJoints || d.j_regressor.cols() != v) {
    fail("J_regressor", fmt::format("is {} x {}, expected 24 x {}", d.j_regressor.rows(),
                                    d.j_regressor.cols(), v));
  }
  if (d.weights.rows() != v || d.weights.cols() != kNumJoints) {
    fail("weights",
         fmt::format("is {} x {}, expected {} x 24", d.weights.rows(), d.weights.cols(), v));
  }
  for (Eigen::Index i = 0; i < v; ++i) {
    double sum = 0;
    for (Eigen::SparseMatrix<double, Eigen::RowMajor>::InnerIterator it(d.weights, i); it; ++it) {
      if (!std::isfinite(it.value()) || it.value() < -1e-6)
        fail("weights", fmt::format("row {} holds a negative or non-finite weight", i));
      sum += it.value();
    }
    if (std::abs(sum - 1.0) > 1e-3)
      fail("weights", fmt::format("row {} sums to {}, not 1", i, sum));
  }
  for (int k = 0; k < kNumJoints; ++k) {
    const int p = d.parents[static_cast<std::size_t>(k)];
    if ((k == 0 && p != -1) || (k > 0 && (p < 0 || p >= k))) {
      fail("kintree_table", fmt::format("gives joint {} the parent {}", k, p));
    }
  }
  if (!d.mirror.empty()) {
    if (d.mirror.size() != static_cast<std::size_t>(v)) fail("mirror", "size differs from V");
    for (std::size_t i = 0; i < d.mirror.size(); ++i) {
      const int m = d.mirror[i];
      if (m < 0 || m >= v || d.mirror[static_cast<std::size_t>(m)] != static_cast<int>(i)) {
        fail("mirror", fmt::format("is not an involution at vertex {}", i));
      }
    }
  }
}

}  // namespace

BodyModel::BodyModel(BodyModelData data) : data_(std::move(data)) {
  validate(data_);
  if (data_.hierarchy.numLevels() == 0) {
    data_.hierarchy = MeshHierarchy::build(numVertices(), data_.faces);
  }
  j_template_ = data_.j_regressor * data_.v_template;
  const Eigen::Index b = data_.shapedirs.cols();
  j_shapedirs_.resize(3 * kNumJoints, b);
  for (Eigen::Index k = 0; k < b; ++k) {
    const Eigen::Map<const Points3> dir(data_.shapedirs.col(k).data(), numVertices(), 3);
    const Points3 jd = data_.j_regressor * dir;
    for (int j = 0; j < kNumJoints; ++j) {
      for (int c = 0; c < 3; ++c) j_shapedirs_(3 * j + c, k) = jd(j, c);
    }
  }
}

Eigen::VectorXd BodyModel::fitBetas(const Eigen::VectorXd& betas) const {
  Eigen::VectorXd b = Eigen::VectorXd::Zero(numBetas());
  const Eigen::Index n = std::min<Eigen::Index>(betas.size(), numBetas());
  b.head(n) = betas.head(n);
  return b;
}

Points3 BodyModel::shapedVertices(const Eigen::VectorXd& betas) const {
  const Eigen::VectorXd offsets = data_.shapedirs * fitBetas(betas);
  return data_.v_template + Eigen::Map<const Points3>(offsets.data(), numVertices(), 3);
}

JointPositions BodyModel::restJoints(const Eigen::VectorXd& betas) const {
  const Eigen::VectorXd offsets = j_shapedirs_ * fitBetas(betas);
  return j_template_ + Eigen::Map<const JointPositions>(offsets.data());
}

JointPositions BodyModel::regressJoints(const Points3& vertices) const {
  if (vertices.rows() != numVertices()) {
    throw InputError(fmt::format("regressJoints: mesh has {} vertices, the model {}",
                                 vertices.rows(), numVertices()));
  }
  return data_.j_regressor * vertices;
}

JointRotations localFromGlobal(const std::array<int, kNumJoints>& parents,
                               const JointRotations& global) {
  JointRotations local;
  for (int k = 0; k < kNumJoints; ++k) {
    const int p = parents[static_cast<std::size_t>(k)];
    local[static_cast<std::size_t>(k)] =
        p < 0 ? global[0]
              : Eigen::Matrix3d(global[static_cast<std::size_t>(p)].transpose() *
                                global[static_cast<std::size_t>(k)]);
  }
  return local;
}

BodyParams mirrorParams(const BodyParams& params) {
  BodyParams m = params;
  for (int k = 0; k < kNumJoints; ++k) {
    const Eigen::RowVector3d a = params.pose.row(kMirrorJoint[static_cast<std::size_t>(k)]);
    m.pose.row(k) << a.x(), -a.y(), -a.z();
  }
  m.transl.x() = -params.transl.x();
  return m;
}

PosedSkeleton poseSkeleton(const std::array<int, kNumJoints>& parents,
                           const JointPositions& rest_joints,
                           const std::array<Eigen::Matrix3d, kNumJoints>& local_rotations) {
  PosedSkeleton s;
  for (int k = 0; k < kNumJoints; ++k) {
    const auto uk = static_cast<std::size_t>(k);
    const int p = parents[uk];
    const Eigen::Vector3d jk = rest_joints.row(k).transpose();
    if (p < 0) {
      s.rotations[uk] = local_rotations[uk];
      s.joints.row(k) = jk.transpose();
    } else {
      const auto up = static_cast<std::size_t>(p);
      s.rotations[uk] = s.rotations[up] * local_rotations[uk];
      s.joints.row(k) =
          (s.rotations[up] * (jk - rest_joints.row(p).transpose()) + s.joints.row(p).transpose())
              .transpose();
    }
    s.skin[uk] << s.rotations[uk], s.joints.row(k).transpose() - s.rotations[uk] * jk;
  }
  return s;
}

Points3 skinVertices(const Points3& rest,
                     const Eigen::SparseMatrix<double, Eigen::RowMajor>& weights,
                     const PosedSkeleton& skeleton, const Eigen::Vector3d& transl) {
  check(weights.rows() == rest.rows() && weights.cols() == kNumJoints,
        "skinVertices: weights do not match the vertices");
  Points3 out(rest.rows(), 3);
  for (Eigen::Index i = 0; i < rest.rows(); ++i) {
    Eigen::Matrix<double, 3, 4> m = Eigen::Matrix<double, 3, 4>::Zero();
    for (Eigen::SparseMatrix<double, Eigen::RowMajor>::InnerIterator it(weights, i); it; ++it) {
      m += it.value() * skeleton.skin[static_cast<std::size_t>(it.col())];
    }
    out.row(i) = (m.leftCols<3>() * rest.row(i).transpose() + m.col(3) + transl).transpose();
  }
  return out;
}

BodyParams BodyModel::transformParams(const BodyParams& params, const Eigen::Matrix3d& r,
                                      const Eigen::Vector3d& t) const {
  BodyParams out = params;
  const Eigen::Vector3d j0 = restJoints(params.betas).row(0).transpose();
  out.pose.row(0) =
      matrixToAxisAngle(r * axisAngleToMatrix(params.pose.row(0).transpose())).transpose();
  out.transl = r * (j0 + params.transl) + t - j0;
  return out;
}

BodyOutput BodyModel::forward(const BodyParams& params, const ForwardOptions& options) const {
  std::array<Eigen::Matrix3d, kNumJoints> local;
  for (int k = 0; k < kNumJoints; ++k)
    local[static_cast<std::size_t>(k)] = axisAngleToMatrix(params.pose.row(k).transpose());
  const PosedSkeleton skeleton = poseSkeleton(data_.parents, restJoints(params.betas), local);
  BodyOutput out;
  out.rotations = skeleton.rotations;
  out.joints = skeleton.joints.rowwise() + params.transl.transpose();
  if (!options.vertices) return out;
  Points3 shaped = shapedVertices(params.betas);
  if (options.pose_blend_shapes && hasPoseBlendShapes()) {
    Eigen::VectorXd features(207);
    for (int k = 1; k < kNumJoints; ++k) {
      const Eigen::Matrix3d d = local[static_cast<std::size_t>(k)] - Eigen::Matrix3d::Identity();
      for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) features[9 * (k - 1) + 3 * i + j] = d(i, j);
      }
    }
    const Eigen::VectorXd offsets = data_.posedirs * features;
    shaped += Eigen::Map<const Points3>(offsets.data(), numVertices(), 3);
  }
  out.vertices = skinVertices(shaped, data_.weights, skeleton, params.transl);
  return out;
}

std::vector<BodyOutput> BodyModel::forward(const std::vector<BodyParams>& batch,
                                           const ForwardOptions& options) const {
  std::vector<BodyOutput> out;
  out.reserve(batch.size());
  for (const BodyParams& p : batch) out.push_back(forward(p, options));
  return out;
}

}  // namespace hmr

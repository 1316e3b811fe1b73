#include "hmr/solve/fit.h"

#include <ceres/ceres.h>
#include <fmt/format.h>

#include <Eigen/Dense>
#include <chrono>
#include <cmath>
#include <functional>
#include <nanoflann.hpp>
#include <nlohmann/json.hpp>
#include <numbers>
#include <optional>

#include "hmr/body/joint_limits.h"
#include "hmr/body/rotation.h"
#include "hmr/core/error.h"
#include "hmr/core/procrustes.h"
#include "hmr/io/json_file.h"
#include "hmr/solve/lbs_jacobian.h"

namespace hmr {
namespace {

using RowJacobian = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

BodyParams unpack(const double* x, int nb) {
  BodyParams p;
  for (int i = 0; i < 72; ++i) p.pose.data()[i] = x[i];
  p.betas = Eigen::Map<const Eigen::VectorXd>(x + 72, nb);
  p.transl = Eigen::Map<const Eigen::Vector3d>(x + 72 + nb);
  return p;
}

void pack(const BodyParams& p, int nb, double* x) {
  for (int i = 0; i < 72; ++i) x[i] = p.pose.data()[i];
  for (int b = 0; b < nb; ++b) x[72 + b] = b < p.betas.size() ? p.betas[b] : 0.0;
  for (int c = 0; c < 3; ++c) x[72 + nb + c] = p.transl[c];
}

// The linearization at the parameters Ceres asks about, shared by all residual blocks (Ceres
// evaluates every block at one parameter vector before moving on).
struct Shared {
  const BodyModel& model;
  LbsLinearization lin;
  int n;
  std::vector<double> x;
  BodyParams params;
  explicit Shared(const BodyModel& m) : model(m), lin(m), n(lin.numParams()) {}
  void at(const double* p) {
    if (!x.empty() && std::equal(x.begin(), x.end(), p)) return;
    x.assign(p, p + n);
    params = unpack(p, model.numBetas());
    lin.setState(params);
  }
};

struct Correspondence {
  Eigen::Vector3d point;
  std::array<int, 3> vertex;
  Eigen::Vector3d bary;
};

// Barycentric coordinates of the point of triangle abc closest to p (Ericson 5.1.5).
Eigen::Vector3d closestBarycentric(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                   const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return {1, 0, 0};
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return {0, 1, 0};
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) {
    const double v = d1 / (d1 - d3);
    return {1 - v, v, 0};
  }
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return {0, 0, 1};
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) {
    const double w = d2 / (d2 - d6);
    return {1 - w, 0, w};
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    const double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    return {0, 1 - w, w};
  }
  const double denom = 1.0 / (va + vb + vc);
  return {1 - (vb + vc) * denom, vb * denom, vc * denom};
}

struct CloudAdaptor {
  const Points3& v;
  std::size_t kdtree_get_point_count() const { return static_cast<std::size_t>(v.rows()); }
  double kdtree_get_pt(std::size_t i, std::size_t d) const {
    return v(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(d));
  }
  template <class B>
  bool kdtree_get_bbox(B&) const {
    return false;
  }
};

std::vector<Correspondence> closestPoints(const Points3& mesh, const Faces3& faces,
                                          const std::vector<std::vector<int>>& vertex_faces,
                                          const std::vector<Eigen::Vector3d>& points) {
  using Tree =
      nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, CloudAdaptor>,
                                          CloudAdaptor, 3>;
  const CloudAdaptor adaptor{mesh};
  Tree tree(3, adaptor, nanoflann::KDTreeSingleIndexAdaptorParams(16));
  tree.buildIndex();
  std::vector<Correspondence> out;
  out.reserve(points.size());
  for (const Eigen::Vector3d& p : points) {
    unsigned nearest = 0;
    double d2 = 0;
    tree.knnSearch(p.data(), 1, &nearest, &d2);
    Correspondence best{p, {0, 0, 0}, {1, 0, 0}};
    double best_d = std::numeric_limits<double>::infinity();
    for (const int f : vertex_faces[nearest]) {
      const std::array<int, 3> tri = {faces(f, 0), faces(f, 1), faces(f, 2)};
      const Eigen::Vector3d bary =
          closestBarycentric(p, mesh.row(tri[0]), mesh.row(tri[1]), mesh.row(tri[2]));
      const Eigen::Vector3d q = bary[0] * mesh.row(tri[0]).transpose() +
                                bary[1] * mesh.row(tri[1]).transpose() +
                                bary[2] * mesh.row(tri[2]).transpose();
      if ((q - p).squaredNorm() < best_d) {
        best_d = (q - p).squaredNorm();
        best = {p, tri, bary};
      }
    }
    out.push_back(best);
  }
  return out;
}

// The faces around each vertex.
std::vector<std::vector<int>> vertexFaces(const BodyModel& model) {
  std::vector<std::vector<int>> out(static_cast<std::size_t>(model.numVertices()));
  const Faces3& faces = model.data().faces;
  for (Eigen::Index f = 0; f < faces.rows(); ++f) {
    for (int k = 0; k < 3; ++k)
      out[static_cast<std::size_t>(faces(f, k))].push_back(static_cast<int>(f));
  }
  return out;
}

// One term: residuals and (optionally) their Jacobian, at the shared state.
using TermFn = std::function<void(Shared&, double* residuals, RowJacobian* jacobian)>;

class TermCost : public ceres::CostFunction {
 public:
  TermCost(Shared& shared, int residuals, TermFn fn) : shared_(shared), fn_(std::move(fn)) {
    set_num_residuals(residuals);
    mutable_parameter_block_sizes()->push_back(shared.n);
  }
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    shared_.at(parameters[0]);
    if (jacobians == nullptr || jacobians[0] == nullptr) {
      fn_(shared_, residuals, nullptr);
      return true;
    }
    RowJacobian j(num_residuals(), shared_.n);
    fn_(shared_, residuals, &j);
    std::copy(j.data(), j.data() + j.size(), jacobians[0]);
    return true;
  }

 private:
  Shared& shared_;
  TermFn fn_;
};

// The tangent space is LbsLinearization's step; the cost functions already give Jacobians with
// respect to it, so the plus-Jacobian is the identity.
class BodyManifold : public ceres::Manifold {
 public:
  explicit BodyManifold(const Shared& shared) : shared_(shared) {}
  int AmbientSize() const override { return shared_.n; }
  int TangentSize() const override { return shared_.n; }
  bool Plus(const double* x, const double* delta, double* x_plus_delta) const override {
    const int nb = shared_.model.numBetas();
    pack(shared_.lin.retract(unpack(x, nb), Eigen::Map<const Eigen::VectorXd>(delta, shared_.n)),
         nb, x_plus_delta);
    return true;
  }
  bool PlusJacobian(const double*, double* jacobian) const override {
    Eigen::Map<RowJacobian>(jacobian, shared_.n, shared_.n).setIdentity();
    return true;
  }
  bool Minus(const double* y, const double* x, double* y_minus_x) const override {
    for (int i = 0; i < shared_.n; ++i) y_minus_x[i] = y[i] - x[i];
    return true;
  }
  bool MinusJacobian(const double*, double* jacobian) const override {
    Eigen::Map<RowJacobian>(jacobian, shared_.n, shared_.n).setIdentity();
    return true;
  }

 private:
  const Shared& shared_;
};

struct Terms {
  std::vector<std::string> names;
  std::vector<int> sizes;
  std::vector<TermFn> fns;
  std::vector<bool> robust;
  void add(std::string name, int size, TermFn fn, bool is_robust = false) {
    names.push_back(std::move(name));
    sizes.push_back(size);
    fns.push_back(std::move(fn));
    robust.push_back(is_robust);
  }
};

Terms buildTerms(const BodyModel& model, const PosePrior* prior, const KeypointSet& keypoints,
                 const std::vector<Correspondence>& corr, const FitOptions& o, const BodyParams& at,
                 const FitAnchor* anchor = nullptr) {
  Terms t;
  const int nb = model.numBetas();
  for (int k = 0; k < kNumJoints; ++k) {
    const double w = keypoints.weight[static_cast<std::size_t>(k)];
    if (w <= 0) continue;
    const Eigen::Vector3d target = keypoints.positions.row(k).transpose();
    const double s = std::sqrt(w) / o.keypoint_sigma_m;
    t.add(fmt::format("keypoint {}", kSmplJointNames[static_cast<std::size_t>(k)]), 3,
          [k, target, s](Shared& sh, double* r, RowJacobian* j) {
            Eigen::Matrix<double, 3, Eigen::Dynamic> jac(3, sh.n);
            const Eigen::Vector3d p = sh.lin.joint(k, jac);
            Eigen::Map<Eigen::Vector3d> out(r);
            out = s * (p - target);
            if (j != nullptr) *j = s * jac;
          });
  }
  for (const Correspondence& c : corr) {
    const double s = 1.0 / o.point_sigma_m;
    t.add(
        "point", 3,
        [c, s](Shared& sh, double* r, RowJacobian* j) {
          Eigen::Matrix<double, 3, Eigen::Dynamic> jac(3, sh.n),
              total = Eigen::Matrix<double, 3, Eigen::Dynamic>::Zero(3, sh.n);
          Eigen::Vector3d q = Eigen::Vector3d::Zero();
          for (int k = 0; k < 3; ++k) {
            q += c.bary[k] * sh.lin.vertex(c.vertex[static_cast<std::size_t>(k)], jac);
            if (j != nullptr) total += c.bary[k] * jac;
          }
          Eigen::Map<Eigen::Vector3d> out(r);
          out = s * (q - c.point);
          if (j != nullptr) *j = s * total;
        },
        true);
  }
  // Local axis-angle of joints 1..23 and its Jacobian (69 x n).
  auto bodyPose = [](Shared& sh, Eigen::VectorXd& theta, RowJacobian* dtheta) {
    theta.resize(69);
    if (dtheta != nullptr) dtheta->setZero(69, sh.n);
    for (int k = 1; k < kNumJoints; ++k) {
      const Eigen::Vector3d w = sh.params.pose.row(k).transpose();
      theta.segment<3>(3 * (k - 1)) = w;
      if (dtheta != nullptr)
        dtheta->block<3, 3>(3 * (k - 1), 3 * k) = sh.lin.localRotationJacobian(k, w);
    }
  };
  if (prior != nullptr && o.pose_prior_weight > 0) {
    Eigen::VectorXd theta(69);
    for (int k = 1; k < kNumJoints; ++k) theta.segment<3>(3 * (k - 1)) = at.pose.row(k).transpose();
    const int comp = prior->bestComponent(theta);
    const double w = o.pose_prior_weight;
    t.add("pose prior", 69, [prior, comp, w, bodyPose](Shared& sh, double* r, RowJacobian* j) {
      Eigen::VectorXd th;
      RowJacobian dth;
      bodyPose(sh, th, j != nullptr ? &dth : nullptr);
      Eigen::Map<Eigen::VectorXd> out(r, 69);
      out = w * prior->whitened(th, comp);
      if (j != nullptr) *j = w * prior->precisionCholesky(comp).transpose() * dth;
    });
  }
  if (o.shape_weight > 0) {
    const double w = o.shape_weight;
    t.add("shape prior", nb, [w, nb](Shared& sh, double* r, RowJacobian* j) {
      Eigen::Map<Eigen::VectorXd> out(r, nb);
      out = w * sh.params.betas;
      if (j != nullptr) {
        j->setZero(nb, sh.n);
        j->block(0, 72, nb, nb).diagonal().setConstant(w);
      }
    });
  }
  if (anchor != nullptr) {
    for (int k = 0; k < kNumJoints; ++k) {
      const double w = anchor->pose_weight[static_cast<std::size_t>(k)];
      if (w <= 0) continue;
      const Eigen::Vector3d ref = anchor->reference.pose.row(k).transpose();
      t.add(fmt::format("stay close {}", kSmplJointNames[static_cast<std::size_t>(k)]), 3,
            [k, w, ref](Shared& sh, double* r, RowJacobian* j) {
              const Eigen::Vector3d theta = sh.params.pose.row(k).transpose();
              Eigen::Map<Eigen::Vector3d> out(r);
              out = w * (theta - ref);
              if (j != nullptr) {
                j->setZero(3, sh.n);
                j->block<3, 3>(0, 3 * k) = w * sh.lin.localRotationJacobian(k, theta);
              }
            });
    }
    if (anchor->shape_weight > 0) {
      const double w = anchor->shape_weight;
      Eigen::VectorXd ref = anchor->reference.betas;
      ref.conservativeResizeLike(Eigen::VectorXd::Zero(nb));
      t.add("stay close shape", nb, [w, nb, ref](Shared& sh, double* r, RowJacobian* j) {
        Eigen::Map<Eigen::VectorXd> out(r, nb);
        out = w * (sh.params.betas - ref);
        if (j != nullptr) {
          j->setZero(nb, sh.n);
          j->block(0, 72, nb, nb).diagonal().setConstant(w);
        }
      });
    }
  }
  if (o.limit_weight > 0) {
    const double w = o.limit_weight;
    t.add("joint limits", 69, [w, bodyPose](Shared& sh, double* r, RowJacobian* j) {
      Eigen::VectorXd th;
      RowJacobian dth;
      bodyPose(sh, th, j != nullptr ? &dth : nullptr);
      if (j != nullptr) j->setZero(69, sh.n);
      for (int q = 0; q < 69; ++q) {
        const JointLimit& l = jointLimits()[static_cast<std::size_t>(1 + q / 3)];
        const double lo = l.lo[q % 3], hi = l.hi[q % 3];
        double sign = 0;
        r[q] = 0;
        if (th[q] < lo) {
          r[q] = w * (lo - th[q]);
          sign = -1;
        } else if (th[q] > hi) {
          r[q] = w * (th[q] - hi);
          sign = 1;
        }
        if (j != nullptr && sign != 0) j->row(q) = sign * w * dth.row(q);
      }
    });
  }
  return t;
}

std::vector<Eigen::Vector3d> subsample(const std::vector<Eigen::Vector3f>& points, int max_points) {
  std::vector<Eigen::Vector3d> out;
  const std::size_t n = points.size(),
                    take = std::min<std::size_t>(n, static_cast<std::size_t>(max_points));
  for (std::size_t q = 0; q < take; ++q) out.push_back(points[q * n / take].cast<double>());
  return out;
}

// The rest skeleton rigidly aligned to the torso keypoints (Kabsch), or facing the sensor at
// the points' centroid when there are too few keypoints.
BodyParams initialParams(const BodyModel& model, const KeypointSet& kp,
                         const std::vector<Eigen::Vector3d>& points) {
  BodyParams p;
  p.betas = Eigen::VectorXd::Zero(model.numBetas());
  const JointPositions rest = model.restJoints(p.betas);
  std::vector<int> torso;
  for (const int k : {0, 1, 2, 3, 6, 9, 12, 13, 14, 15, 16, 17}) {
    if (kp.weight[static_cast<std::size_t>(k)] > 0) torso.push_back(k);
  }
  const Eigen::Vector3d j0 = rest.row(0).transpose();
  if (torso.size() >= 3) {
    Eigen::Vector3d ma = Eigen::Vector3d::Zero(), mb = Eigen::Vector3d::Zero();
    for (const int k : torso) {
      ma += rest.row(k).transpose();
      mb += kp.positions.row(k).transpose();
    }
    ma /= static_cast<double>(torso.size());
    mb /= static_cast<double>(torso.size());
    Eigen::Matrix3d h = Eigen::Matrix3d::Zero();
    for (const int k : torso)
      h += (rest.row(k).transpose() - ma) * (kp.positions.row(k).transpose() - mb).transpose();
    const Eigen::Matrix3d r = procrustesRotation(h);
    p.pose.row(0) = matrixToAxisAngle(r).transpose();
    p.transl = mb - r * ma + r * j0 - j0;
    return p;
  }
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const auto& q : points) c += q;
  c /= static_cast<double>(std::max<std::size_t>(points.size(), 1));
  // Upright (model y -> +z), facing the origin (the sensor).
  const double heading = std::atan2(-c.y(), -c.x());
  Eigen::Matrix3d facing_x;
  facing_x << 0, 0, 1, 1, 0, 0, 0, 1, 0;
  const Eigen::Matrix3d r =
      Eigen::AngleAxisd(heading, Eigen::Vector3d::UnitZ()).toRotationMatrix() * facing_x;
  p.pose.row(0) = matrixToAxisAngle(r).transpose();
  p.transl = c - j0;
  return p;
}

}  // namespace

nlohmann::json fitSummaryToJson(const FitSummary& s) {
  return {{"termination", terminationName(s.termination)},
          {"converged", s.converged()},
          {"message", s.message},
          {"iterations", s.iterations},
          {"initial_cost", s.initial_cost},
          {"final_cost", s.final_cost},
          {"points_used", s.points_used},
          {"keypoints_used", s.keypoints_used},
          {"seconds", s.seconds}};
}

FitSummary fitSummaryFromJson(const nlohmann::json& j, const std::string& what) {
  FitSummary s;
  withJsonErrors(what, [&] {
    if (!j.is_object()) throw InputError(what + ": the fit summary must be an object");
    const std::string name = j.at("termination").get<std::string>();
    const std::optional<Termination> t = terminationFromName(name);
    if (!t) throw InputError(fmt::format("{}: unknown termination '{}'", what, name));
    s.termination = *t;
    s.message = j.value("message", "");
    s.iterations = jsonInt(j, "iterations", 0, what);
    s.initial_cost = j.value("initial_cost", 0.0);
    s.final_cost = j.value("final_cost", 0.0);
    s.points_used = jsonInt(j, "points_used", 0, what);
    s.keypoints_used = jsonInt(j, "keypoints_used", 0, what);
    s.seconds = j.value("seconds", 0.0);
  });
  return s;
}

std::string FitOptions::Check() const {
  return OptionCheck()
      .require(keypoint_sigma_m > 0, "keypoint_sigma_m", "be > 0", keypoint_sigma_m)
      .require(point_sigma_m > 0, "point_sigma_m", "be > 0", point_sigma_m)
      .require(point_robust_m > 0, "point_robust_m", "be > 0", point_robust_m)
      .require(pose_prior_weight >= 0, "pose_prior_weight", "be >= 0", pose_prior_weight)
      .require(shape_weight >= 0, "shape_weight", "be >= 0", shape_weight)
      .require(limit_weight >= 0, "limit_weight", "be >= 0", limit_weight)
      .require(max_points >= 0, "max_points", "be >= 0", max_points)
      .require(rounds >= 1, "rounds", "be >= 1", rounds)
      .require(iterations_per_round >= 1, "iterations_per_round", "be >= 1", iterations_per_round)
      .problem();
}

const JsonFields<FitOptions>& fitOptionsFields() {
  static const JsonFields<FitOptions> fields =
      JsonFields<FitOptions>()
          .add("keypoint_sigma_m", &FitOptions::keypoint_sigma_m)
          .add("point_sigma_m", &FitOptions::point_sigma_m)
          .add("point_robust_m", &FitOptions::point_robust_m)
          .add("pose_prior_weight", &FitOptions::pose_prior_weight)
          .add("shape_weight", &FitOptions::shape_weight)
          .add("limit_weight", &FitOptions::limit_weight)
          .add("max_points", &FitOptions::max_points)
          .add("rounds", &FitOptions::rounds)
          .add("iterations_per_round", &FitOptions::iterations_per_round);
  return fields;
}

nlohmann::json toJson(const FitOptions& options) {
  nlohmann::json j;
  fitOptionsFields().write(options, j);
  return j;
}

FitOptions fitOptionsFromJson(const nlohmann::json& json, const std::string& what) {
  return readOptionsJson(fitOptionsFields(), json, what);
}

FitTerms evaluateFitTerms(const BodyModel& model, const PosePrior* prior,
                          const KeypointSet& keypoints, const std::vector<Eigen::Vector3f>& points,
                          const FitOptions& options, const BodyParams& params,
                          const BodyParams* correspondences_at, const FitAnchor* anchor) {
  Shared shared(model);
  std::vector<double> x(static_cast<std::size_t>(shared.n));
  pack(params, model.numBetas(), x.data());
  shared.at(x.data());
  const std::vector<std::vector<int>> vertex_faces = vertexFaces(model);
  const BodyParams& corr_at = correspondences_at != nullptr ? *correspondences_at : params;
  const auto corr = closestPoints(model.forward(corr_at).vertices, model.data().faces, vertex_faces,
                                  subsample(points, options.max_points));
  const Terms terms = buildTerms(model, prior, keypoints, corr, options, corr_at, anchor);
  FitTerms out;
  for (std::size_t i = 0; i < terms.fns.size(); ++i) {
    Eigen::VectorXd r(terms.sizes[i]);
    RowJacobian j;
    terms.fns[i](shared, r.data(), &j);
    out.names.push_back(terms.names[i]);
    out.residuals.push_back(r);
    out.jacobians.push_back(j);
  }
  return out;
}

namespace {

// Stops Ceres at the next iteration once the job is cancelled (the parameters keep the last
// accepted step).
class CancelCallback final : public ceres::IterationCallback {
 public:
  explicit CancelCallback(const Control& control) : control_(control) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary&) override {
    if (!control_.cancelled()) return ceres::SOLVER_CONTINUE;
    cancelled = true;
    return ceres::SOLVER_TERMINATE_SUCCESSFULLY;
  }
  bool cancelled = false;

 private:
  const Control& control_;
};

}  // namespace

FitResult fitBody(const BodyModel& model, const PosePrior* prior, const KeypointSet& keypoints,
                  const std::vector<Eigen::Vector3f>& points, const FitOptions& options,
                  const BodyParams* init, const Control& control, const FitAnchor* anchor) {
  requireValid(options.Check(), "fit options");
  const auto start = std::chrono::steady_clock::now();
  if (keypoints.count() == 0 && points.empty())
    throw InputError("fit: no keypoints and no points to fit");
  if (!keypoints.positions.allFinite()) throw InputError("fit: keypoints hold non-finite values");
  for (const auto& p : points) {
    if (!p.allFinite()) throw InputError("fit: the point cloud holds non-finite values");
  }
  const std::vector<Eigen::Vector3d> sample = subsample(points, options.max_points);
  const std::vector<std::vector<int>> vertex_faces = vertexFaces(model);
  BodyParams params = init != nullptr ? *init : initialParams(model, keypoints, sample);
  if (params.betas.size() != model.numBetas())
    params.betas.conservativeResizeLike(Eigen::VectorXd::Zero(model.numBetas()));
  Shared shared(model);
  std::vector<double> x(static_cast<std::size_t>(shared.n));
  FitResult result;
  result.summary.points_used = static_cast<int>(sample.size());
  result.summary.keypoints_used = keypoints.count();
  // A cold start first aligns the skeleton to the keypoints alone; then points join in, with
  // closest points found again every round.
  const bool warmup = init == nullptr && keypoints.count() >= 5 && !sample.empty();
  const int rounds = options.rounds + (warmup ? 1 : 0);
  bool all_converged = true;
  std::optional<Termination> stopped;
  for (int round = 0; round < rounds; ++round) {
    if (control.report(
            {static_cast<std::size_t>(round), static_cast<std::size_t>(rounds), "fit"})) {
      stopped = Termination::kCancelled;
      break;
    }
    const bool use_points = !(warmup && round == 0);
    std::vector<Correspondence> corr;
    if (use_points && !sample.empty())
      corr =
          closestPoints(model.forward(params).vertices, model.data().faces, vertex_faces, sample);
    const Terms terms = buildTerms(model, prior, keypoints, corr, options, params, anchor);
    pack(params, model.numBetas(), x.data());
    shared.x.clear();
    ceres::Problem::Options problem_options;
    problem_options.manifold_ownership = ceres::TAKE_OWNERSHIP;
    ceres::Problem problem(problem_options);
    for (std::size_t i = 0; i < terms.fns.size(); ++i) {
      ceres::LossFunction* loss =
          terms.robust[i] ? new ceres::CauchyLoss(options.point_robust_m / options.point_sigma_m)
                          : nullptr;
      problem.AddResidualBlock(new TermCost(shared, terms.sizes[i], terms.fns[i]), loss, x.data());
    }
    problem.SetManifold(x.data(), new BodyManifold(shared));
    ceres::Solver::Options so;
    so.linear_solver_type = ceres::DENSE_NORMAL_CHOLESKY;
    so.max_num_iterations = options.iterations_per_round;
    so.num_threads = 1;
    so.logging_type = ceres::SILENT;
    so.function_tolerance = 1e-7;
    so.gradient_tolerance = 1e-10;
    so.parameter_tolerance = 1e-9;
    CancelCallback cancel(control);
    so.callbacks.push_back(&cancel);
    ceres::Solver::Summary s;
    ceres::Solve(so, &problem, &s);
    if (round == 0) result.summary.initial_cost = s.initial_cost;
    result.summary.final_cost = s.final_cost;
    result.summary.iterations += static_cast<int>(s.iterations.size()) - 1;
    if (s.termination_type == ceres::FAILURE || s.termination_type == ceres::USER_FAILURE) {
      stopped = Termination::kFailure;
      result.summary.message = s.message;
      break;
    }
    all_converged = all_converged && s.termination_type == ceres::CONVERGENCE;
    result.summary.message = s.message;
    params = unpack(x.data(), model.numBetas());
    if (cancel.cancelled) {
      stopped = Termination::kCancelled;
      break;
    }
  }
  if (stopped == Termination::kCancelled) result.summary.message = "cancelled";
  result.summary.termination =
      stopped ? *stopped : (all_converged ? Termination::kConverged : Termination::kNoConvergence);
  result.params = params;
  result.body = model.forward(params);
  result.summary.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

FitResult fitFromColdStart(const BodyModel& model, const PosePrior* prior,
                           const KeypointSet& keypoints, const std::vector<Eigen::Vector3f>& points,
                           const FitOptions& options, int heading_starts, const Control& control) {
  if (keypoints.count() >= 5 || points.empty())
    return fitBody(model, prior, keypoints, points, options, nullptr, control);
  if (heading_starts < 1 || heading_starts > 16)
    throw InputError(fmt::format("fit: heading starts {} must lie in [1, 16]", heading_starts));
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const auto& p : points) c += p.cast<double>();
  c /= static_cast<double>(points.size());
  const Eigen::Vector3d j0 =
      model.restJoints(Eigen::VectorXd::Zero(model.numBetas())).row(0).transpose();
  const double facing = std::atan2(-c.y(), -c.x());
  // Start from the prior's most common pose (arms down), not the T-pose: points only pull
  // the surface towards them, so arms held out where no points are would stay out.
  Eigen::VectorXd body_pose = Eigen::VectorXd::Zero(kBodyPoseDims);
  if (prior != nullptr) {
    int heaviest = 0;
    for (int m = 1; m < prior->numComponents(); ++m) {
      if (prior->weight(m) > prior->weight(heaviest)) heaviest = m;
    }
    body_pose = prior->mean(heaviest);
  }
  FitResult best;
  for (int k = 0; k < heading_starts; ++k) {
    BodyParams start;
    start.betas = Eigen::VectorXd::Zero(model.numBetas());
    for (int q = 0; q < kBodyPoseDims; ++q) start.pose(1 + q / 3, q % 3) = body_pose[q];
    const double heading = facing + 2 * std::numbers::pi * k / heading_starts;
    start.pose.row(0) = matrixToAxisAngle(worldFromModelRotation(heading)).transpose();
    start.transl = c - j0;
    FitResult f = fitBody(model, prior, keypoints, points, options, &start, control);
    const bool cancelled = f.summary.termination == Termination::kCancelled;
    if (k == 0 || f.summary.final_cost < best.summary.final_cost) best = std::move(f);
    if (cancelled) {
      best.summary.termination = Termination::kCancelled;
      break;
    }
  }
  return best;
}

}  // namespace hmr

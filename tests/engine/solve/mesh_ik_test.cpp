#include "hmr/solve/mesh_ik.h"

#include <gtest/gtest.h>

#include <random>

#include "hmr/body/model_npz.h"
#include "hmr/body/rotation.h"
#include "hmr/core/error.h"
#include "hmr/core/random.h"
#include "hmr/metrics/metrics.h"
#include "hmr/sim/pose_sampler.h"
#include "test_util.h"

namespace hmr {
namespace {

const BodyModel& openBody() {
  static const BodyModel m = loadBodyModel(HMR_TEST_MODEL);
  return m;
}

// Random plausible bodies: sampled poses (procedural, within joint limits, plus clip-like
// perturbations), betas ~ N(0, I), random root orientation and translation.
std::vector<BodyParams> randomBodies(int n, unsigned seed) {
  const PoseSampler sampler(nullptr, 10);
  std::mt19937_64 rng(seed);
  std::vector<BodyParams> out;
  for (int i = 0; i < n; ++i) {
    BodyParams p = sampler.sample(rng).params;
    for (int k = 1; k < kNumJoints; ++k) {
      for (int c = 0; c < 3; ++c) p.pose(k, c) += gaussian(rng, 0.15);
    }
    applyJointLimits(p);
    p.pose.row(0) << gaussian(rng, 1.0), gaussian(rng, 1.0), gaussian(rng, 1.0);
    p.transl << gaussian(rng, 5), gaussian(rng, 5), gaussian(rng, 1);
    out.push_back(p);
  }
  return out;
}

TEST(MeshIk, EveryJointHasAVertexSet) {
  const MeshIk ik(openBody());
  for (int k = 0; k < kNumJoints; ++k)
    EXPECT_GE(ik.vertexSet(k).size(), 8u) << kSmplJointNames[static_cast<std::size_t>(k)];
}

TEST(MeshIk, RoundTripOf1000BodiesIsExact) {
  const MeshIk ik(openBody());
  double worst_vertex = 0, worst_angle = 0, worst_beta = 0;
  const std::vector<BodyParams> bodies = randomBodies(1000, 1);
  std::vector<Points3> meshes;
  for (const BodyParams& b : bodies) meshes.push_back(openBody().forward(b).vertices);
  const std::vector<MeshIkResult> results = ik.solve(meshes);  // the batch path
  for (std::size_t q = 0; q < bodies.size(); ++q) {
    const BodyParams& truth = bodies[q];
    const MeshIkResult& r = results[q];
    const BodyOutput mesh{meshes[q], {}, {}};
    worst_vertex = std::max(worst_vertex, (r.vertices - mesh.vertices).rowwise().norm().maxCoeff());
    for (int k = 0; k < kNumJoints; ++k) {
      worst_angle = std::max(
          worst_angle, rotationAngleBetween(axisAngleToMatrix(r.params.pose.row(k).transpose()),
                                            axisAngleToMatrix(truth.pose.row(k).transpose())));
    }
    worst_beta = std::max(worst_beta, (r.params.betas - truth.betas).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(worst_vertex, 1e-3);                         // under 1 mm
  EXPECT_LT(worst_angle, 0.5 * std::numbers::pi / 180);  // under 0.5 degrees
  EXPECT_LT(worst_beta, 0.01);
}

TEST(MeshIk, NoisyMeshesComeBackSmooth) {
  const MeshIk ik(openBody());
  std::mt19937_64 rng(5);
  double mpvpe_sum = 0, noisy_mpere = 0, fixed_mpere = 0;
  const auto bodies = randomBodies(50, 2);
  for (const BodyParams& truth : bodies) {
    const Points3 clean = openBody().forward(truth).vertices;
    Points3 noisy = clean;
    for (Eigen::Index i = 0; i < noisy.size(); ++i) noisy.data()[i] += gaussian(rng, 0.01);
    const MeshIkResult r = ik.solve(noisy);
    mpvpe_sum += mpvpe(r.vertices, clean);
    noisy_mpere += mpere(noisy, clean, openBody().data().faces).value;
    fixed_mpere += mpere(r.vertices, clean, openBody().data().faces).value;
  }
  const double n = static_cast<double>(bodies.size());
  // Measured (fixed seeds): MPVPE 0.79 cm, MPERE 1.136 -> 0.035 (a ratio of 0.031). Bounds:
  // MPVPE 0.85 cm (+0.06 cm, ~8%, for compiler and library rounding that moves the solve),
  // MPERE ratio 0.04 (+30%).
  EXPECT_LT(mpvpe_sum / n, 0.0085);
  EXPECT_LT(fixed_mpere, 0.04 * noisy_mpere);
  std::printf("1 cm noise: MPVPE %.2f cm; MPERE %.3f noisy -> %.3f after MeshIK\n",
              100 * mpvpe_sum / n, noisy_mpere / n, fixed_mpere / n);
}

// A network's mesh errs smoothly, part by part: each joint's region shifted by its own 4 cm
// offset (blended by the skinning weights). Given the true joints, the polish pulls the body's
// joints to them, and the surface follows; the result stays a model mesh (smooth).
// A shape mean (a network's estimate of the betas) centres the polish's betas prior: a strong
// prior keeps the betas at the mean; with the mean the polish refines given betas (shape_rounds
// 0), which it otherwise keeps; a mean of the wrong size is an error.
TEST(MeshIk, AShapeMeanCentresThePolishsBetasPrior) {
  MeshIkOptions o;
  o.shape_rounds = 0;
  o.polish_iterations = 12;
  o.polish_shape_weight = 1e3;
  const MeshIk ik(openBody(), o);
  const BodyParams truth = randomBodies(1, 11).front();
  const Points3 mesh = openBody().forward(truth).vertices;
  Eigen::VectorXd mean = truth.betas;
  mean[0] += 1.5;  // a wrong estimate
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(truth.betas.size());
  const MeshIkResult held = ik.solve(mesh, &zero, nullptr, &mean);
  EXPECT_LT((held.params.betas - mean).norm(), 0.01) << "the strong prior holds the mean";
  const MeshIkResult kept = ik.solve(mesh, &zero);
  EXPECT_EQ(kept.params.betas, zero) << "without a mean the given betas stay";
  o.polish_shape_weight = 1e-3;
  const MeshIk weak(openBody(), o);
  const MeshIkResult fitted = weak.refine(mesh, held.params, nullptr, &mean);
  EXPECT_LT((fitted.params.betas - truth.betas).norm(), 0.2 * (mean - truth.betas).norm())
      << "a weak prior lets the mesh decide";
  const Eigen::VectorXd short_mean = Eigen::VectorXd::Zero(3);
  HMR_EXPECT_THROW_WITH(ik.solve(mesh, &zero, nullptr, &short_mean), InputError, "shape mean");
}

TEST(MeshIk, GivenJointsPullTheBodyTowardsThem) {
  MeshIkOptions guided;
  guided.polish_iterations = 12;
  guided.vertex_sigma_m = 0.1;
  guided.joint_sigma_m = 0.01;
  guided.polish_shape_weight = 1;
  const MeshIk ik(openBody(), guided);
  std::mt19937_64 rng(7);
  double plain_mpjpe = 0, guided_mpjpe = 0, refined_mpjpe = 0, plain_mpvpe = 0, guided_mpvpe = 0;
  const auto bodies = randomBodies(20, 3);
  const auto& w = openBody().data().weights;
  for (const BodyParams& truth : bodies) {
    const BodyOutput clean = openBody().forward(truth);
    Points3 shift(kNumJoints, 3);
    for (Eigen::Index i = 0; i < shift.size(); ++i) shift.data()[i] = gaussian(rng, 0.04);
    const Points3 distorted = clean.vertices + Points3(w * shift);
    KeypointSet joints;
    joints.positions = clean.joints;
    joints.weight.fill(1);
    const MeshIkResult a = ik.solve(distorted), b = ik.solve(distorted, nullptr, &joints);
    const auto jointError = [&](const MeshIkResult& r) {
      return mpjpe(openBody().forward(r.params).joints, clean.joints);
    };
    plain_mpjpe += jointError(a);
    guided_mpjpe += jointError(b);
    // The polish alone from the plain answer (refine) reaches the guided one.
    const MeshIkResult c = ik.refine(distorted, a.params, &joints);
    refined_mpjpe += jointError(c);
    plain_mpvpe += mpvpe(a.vertices, clean.vertices);
    guided_mpvpe += mpvpe(b.vertices, clean.vertices);
    EXPECT_LT((openBody().forward(b.params).vertices - b.vertices).cwiseAbs().maxCoeff(), 1e-9);
  }
  const double n = static_cast<double>(bodies.size());
  std::printf(
      "smooth 4 cm distortion: MPJPE %.2f -> %.2f cm, MPVPE %.2f -> %.2f cm with the "
      "true joints\n",
      100 * plain_mpjpe / n, 100 * guided_mpjpe / n, 100 * plain_mpvpe / n, 100 * guided_mpvpe / n);
  EXPECT_LT(guided_mpjpe, 0.5 * plain_mpjpe);
  EXPECT_LT(refined_mpjpe, 0.5 * plain_mpjpe);
  HMR_EXPECT_THROW_WITH(ik.refine(Points3::Zero(10, 3), bodies.front()), InputError, "mesh has 10");
  EXPECT_LT(guided_mpvpe, plain_mpvpe);
  // On an exact mesh with its exact joints (and no prior on the shape) nothing moves.
  guided.polish_shape_weight = 0;
  const MeshIk unbiased(openBody(), guided);
  const BodyOutput exact = openBody().forward(bodies.front());
  KeypointSet joints;
  joints.positions = exact.joints;
  joints.weight.fill(1);
  EXPECT_LT((unbiased.solve(exact.vertices, nullptr, &joints).vertices - exact.vertices)
                .rowwise()
                .norm()
                .maxCoeff(),
            1e-3);
}

TEST(MeshIk, BadInputIsAnError) {
  const MeshIk ik(openBody());
  HMR_EXPECT_THROW_WITH(ik.solve(Points3::Zero(10, 3)), InputError, "mesh has 10 vertices");
  Points3 nan = openBody().data().v_template;
  nan(3, 1) = std::numeric_limits<double>::quiet_NaN();
  HMR_EXPECT_THROW_WITH(ik.solve(nan), InputError, "non-finite");
  KeypointSet joints;
  joints.positions(5, 2) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NO_THROW(ik.solve(openBody().data().v_template, nullptr, &joints));  // weight 0: unused
  joints.weight[5] = 1;
  HMR_EXPECT_THROW_WITH(ik.solve(openBody().data().v_template, nullptr, &joints), InputError,
                        "given joint 5 is not finite");
  MeshIkOptions o;
  o.weight_threshold = 2;
  EXPECT_THROW(MeshIk(openBody(), o), InputError);
}

}  // namespace
}  // namespace hmr

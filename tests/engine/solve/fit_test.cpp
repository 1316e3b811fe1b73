// Smplify-Cloud on synthetic persons, and the derivatives of every residual term.
#include "hmr/solve/fit.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <set>

#include "hmr/body/joint_limits.h"
#include "hmr/body/model_npz.h"
#include "hmr/core/error.h"
#include "hmr/core/random.h"
#include "hmr/metrics/metrics.h"
#include "hmr/sim/synth.h"
#include "hmr/solve/lbs_jacobian.h"
#include "shared_assets.h"
#include "test_util.h"

namespace hmr {
namespace {

using test::openBody;

KeypointSet noisyKeypoints(const JointPositions& truth, double sigma, std::mt19937_64& rng) {
  KeypointSet kp;
  for (int k = 0; k < kNumJoints; ++k) {
    for (int c = 0; c < 3; ++c) kp.positions(k, c) = truth(k, c) + gaussian(rng, sigma);
    kp.weight[static_cast<std::size_t>(k)] = 1;
  }
  return kp;
}

Points3 evalJoints(const JointPositions& j) {
  Points3 out(15, 3);
  for (int i = 0; i < 15; ++i) out.row(i) = j.row(kEvalJoints[static_cast<std::size_t>(i)]);
  return out;
}

TEST(Fit, EveryResidualMatchesFiniteDifferences) {
  HMR_SKIP_WITHOUT_SHARED_MOTIONS();
  std::mt19937_64 rng(1);
  const PoseSampler sampler(&test::sharedMotions(), 10);
  PersonSynthOptions po;
  const PersonSample s = synthesizePerson(openBody(), sampler, builtinSensor("hdl64e"), po, 5);
  const KeypointSet kp = noisyKeypoints(s.joints, 0.02, rng);
  FitOptions o;
  o.max_points = 40;
  BodyParams at = s.params;
  for (int i = 3; i < 72; ++i) at.pose.data()[i] += gaussian(rng, 0.2);
  // The joint-limit term is a hinge per axis-angle component: not differentiable where a
  // component sits on its limit. Move every component at least 1e-3 rad off its limits (the
  // finite-difference steps below change a component by ~1e-6), so the term is differentiable
  // at `at` and is checked like every other term, both where it is active (outside the limit)
  // and where it is zero (inside).
  int limits_active = 0;
  for (int k = 1; k < kNumJoints; ++k) {
    for (int c = 0; c < 3; ++c) {
      const JointLimit& l = jointLimits()[static_cast<std::size_t>(k)];
      double& th = at.pose(k, c);
      for (const double edge : {l.lo[c], l.hi[c]})
        if (std::abs(th - edge) < 1e-3) th = edge + (th < edge ? -2e-3 : 2e-3);
      if (th < l.lo[c] || th > l.hi[c]) ++limits_active;
    }
  }
  ASSERT_GE(limits_active, 5) << "the check needs components outside their limits";
  ASSERT_LE(limits_active, 64) << "the check needs components inside their limits";
  FitAnchor anchor;  // the correction refit's stay-close terms
  anchor.reference = s.params;
  anchor.pose_weight.fill(2.0);
  anchor.shape_weight = 1.5;
  const FitTerms base = evaluateFitTerms(openBody(), &test::shippedPosePrior(), kp, s.points, o, at,
                                         nullptr, &anchor);
  LbsLinearization lin(openBody());
  const int n = lin.numParams();
  const double h = 1e-6;
  std::vector<FitTerms> plus, minus;
  for (int c = 0; c < n; ++c) {
    plus.push_back(evaluateFitTerms(openBody(), &test::shippedPosePrior(), kp, s.points, o,
                                    lin.retract(at, Eigen::VectorXd::Unit(n, c) * h), &at,
                                    &anchor));
    minus.push_back(evaluateFitTerms(openBody(), &test::shippedPosePrior(), kp, s.points, o,
                                     lin.retract(at, -Eigen::VectorXd::Unit(n, c) * h), &at,
                                     &anchor));
  }
  std::set<std::string> checked;
  for (std::size_t t = 0; t < base.names.size(); ++t) {
    for (int c = 0; c < n; ++c) {
      if (plus[static_cast<std::size_t>(c)].residuals[t].size() != base.residuals[t].size())
        continue;
      const Eigen::VectorXd fd = (plus[static_cast<std::size_t>(c)].residuals[t] -
                                  minus[static_cast<std::size_t>(c)].residuals[t]) /
                                 (2 * h);
      const Eigen::VectorXd an = base.jacobians[t].col(c);
      // Every term, the joint limits included (`at` is off their hinges, see above).
      ASSERT_TRUE((fd - an).norm() <= 1e-4 * (1 + an.norm()))
          << base.names[t] << ", parameter " << c << ": analytic " << an.transpose()
          << " vs numeric " << fd.transpose();
    }
    checked.insert(base.names[t]);
  }
  EXPECT_TRUE(checked.count("point") && checked.count("pose prior") &&
              checked.count("shape prior") && checked.count("keypoint pelvis") &&
              checked.count("joint limits") && checked.count("stay close pelvis") &&
              checked.count("stay close left_elbow") && checked.count("stay close shape"));
}

struct Scores {
  double mpjpe = 0, mpvpe = 0, mpere = 0, seconds = 0;
};

Scores fitSyntheticPersons(int count, bool warm) {
  const PoseSampler sampler(&test::sharedMotions(), 10);
  PersonSynthOptions po;
  po.min_distance_m = 5;
  po.max_distance_m = 25;
  po.occluder_probability = 0;
  std::mt19937_64 rng(9);
  Scores s;
  for (int i = 0; i < count; ++i) {
    const PersonSample p = synthesizePerson(openBody(), sampler, builtinSensor("hdl64e"), po,
                                            100 + static_cast<std::uint64_t>(i));
    const KeypointSet kp = noisyKeypoints(p.joints, 0.02, rng);
    BodyParams near = p.params;
    if (warm) {  // the studio's edit-then-refit: start close to the answer
      for (int q = 0; q < 72; ++q) near.pose.data()[q] += gaussian(rng, 0.05);
      near.transl += Eigen::Vector3d(gaussian(rng, 0.03), gaussian(rng, 0.03), gaussian(rng, 0.03));
    }
    const FitResult r = fitBody(openBody(), &test::shippedPosePrior(), kp, p.points, FitOptions{},
                                warm ? &near : nullptr);
    s.mpjpe += mpjpe(evalJoints(r.body.joints), evalJoints(p.joints)) / count;
    s.mpvpe += mpvpe(r.body.vertices, p.vertices) / count;
    s.mpere += mpere(r.body.vertices, p.vertices, openBody().data().faces).value / count;
    s.seconds += r.summary.seconds / count;
  }
  return s;
}

TEST(Fit, MeetsTheAccuracyTargetsOnSyntheticPersons) {
  HMR_SKIP_WITHOUT_SHARED_MOTIONS();
  const Scores s = fitSyntheticPersons(24, false);
  std::printf(
      "Smplify-Cloud, HDL-64E 5-25 m, keypoints +- 2 cm: MPJPE %.2f cm, MPVPE %.2f cm, MPERE %.3f, "
      "%.0f ms per fit\n",
      100 * s.mpjpe, 100 * s.mpvpe, s.mpere, 1000 * s.seconds);
  EXPECT_LE(s.mpjpe, 0.02);
  EXPECT_LE(s.mpvpe, 0.03);
  EXPECT_LE(s.mpere, 0.07);
}

TEST(Fit, SummariesAndBadInput) {
  HMR_EXPECT_THROW_WITH(fitBody(openBody(), &test::shippedPosePrior(), KeypointSet{}, {}),
                        InputError, "no keypoints and no points");
  KeypointSet kp;
  kp.weight[0] = 1;
  kp.positions(0, 1) = std::numeric_limits<double>::quiet_NaN();
  HMR_EXPECT_THROW_WITH(fitBody(openBody(), &test::shippedPosePrior(), kp, {}), InputError,
                        "keypoints hold non-finite");
  HMR_EXPECT_THROW_WITH(
      fitBody(openBody(), &test::shippedPosePrior(), KeypointSet{}, {Eigen::Vector3f(1, NAN, 2)}),
      InputError, "non-finite");
  HMR_EXPECT_THROW_WITH(
      KeypointSet::fromJson({{"joints", std::vector<std::vector<double>>(15, {0, 0, 0})}},
                            "kp.json"),
      InputError, "kp.json: \"joints\" has 15 entries, expected 24");
  HMR_EXPECT_THROW_WITH(KeypointSet::fromJson({{"joints", {{"elbow", {0, 0, 0}}}}}, "kp.json"),
                        InputError, "unknown joint name 'elbow'");
  HMR_EXPECT_THROW_WITH(KeypointSet::fromJson({{"points", 1}}, "kp.json"), InputError,
                        "expected an object with \"joints\"");
  const KeypointSet named =
      KeypointSet::fromJson({{"joints", {{"pelvis", {1, 2, 3}}, {"head", {1, 2, 4}}}}}, "kp.json");
  EXPECT_EQ(named.count(), 2);
  // One iteration cannot converge: a summary says so, nothing throws.
  FitOptions o;
  o.iterations_per_round = 1;
  o.rounds = 1;
  std::mt19937_64 rng(2);
  const FitResult r =
      fitBody(openBody(), &test::shippedPosePrior(),
              noisyKeypoints(openBody().forward(BodyParams{}).joints, 0.05, rng), {}, o);
  EXPECT_FALSE(r.summary.converged());
  EXPECT_EQ(r.summary.termination, Termination::kNoConvergence);
  EXPECT_GE(r.summary.iterations, 1);
}

TEST(PosePrior, ShippedPriorLoadsAndPrefersNaturalPoses) {
  EXPECT_EQ(test::shippedPosePrior().numComponents(), 8);
  Eigen::VectorXd natural = Eigen::VectorXd::Zero(69), broken = Eigen::VectorXd::Zero(69);
  const PoseSampler sampler(nullptr, 10);
  std::mt19937_64 rng(4);
  const BodyParams stand = sampler.procedural(Activity::kStand, rng);
  for (int k = 1; k < kNumJoints; ++k)
    natural.segment<3>(3 * (k - 1)) = stand.pose.row(k).transpose();
  broken = natural;
  broken.segment<3>(3 * 3) << -1.5, 0, 0;  // left knee bent backwards
  double c_natural = 0, c_broken = 0;
  test::shippedPosePrior().bestComponent(natural, &c_natural);
  test::shippedPosePrior().bestComponent(broken, &c_broken);
  EXPECT_LT(c_natural + 20, c_broken);
  test::TempDir dir;
  test::writeText(dir / "bad.npz", "nope");
  EXPECT_THROW(PosePrior::load(dir / "bad.npz"), InputError);
}

}  // namespace
}  // namespace hmr

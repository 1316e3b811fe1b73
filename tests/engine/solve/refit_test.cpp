// The correction refit on synthetic persons: no correction keeps a good body, a correction moves
// its chain and leaves the rest, a body turned front to back is fixed by a few corrections.
#include "hmr/solve/refit.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "hmr/core/error.h"
#include "hmr/core/random.h"
#include "hmr/sim/synth.h"
#include "shared_assets.h"

namespace hmr {
namespace {

using test::openBody;

double evalError(const JointPositions& a, const JointPositions& b) {
  double s = 0;
  for (const int k : kEvalJoints) s += (a.row(k) - b.row(k)).norm();
  return s / static_cast<double>(kEvalJoints.size());
}

PersonSample person(std::uint64_t seed) {
  const PoseSampler sampler(nullptr, openBody().numBetas());
  PersonSynthOptions po;
  po.min_distance_m = 6;
  po.max_distance_m = 12;
  po.occluder_probability = 0;
  return synthesizePerson(openBody(), sampler, builtinSensor("hdl64e"), po, seed);
}

// An engine-like body: the truth with some noise on every rotation and on the betas.
BodyParams noisy(const BodyParams& truth, double sigma, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  BodyParams p = truth;
  for (int i = 3; i < 72; ++i) p.pose.data()[i] += gaussian(rng, sigma);
  for (Eigen::Index b = 0; b < p.betas.size(); ++b) p.betas[b] += gaussian(rng, 0.3);
  return p;
}

TEST(Refit, ReachOfAWristCorrection) {
  std::array<bool, kNumJoints> corrected{};
  const int wrist = *smplJointIndex("left_wrist");
  corrected[static_cast<std::size_t>(wrist)] = true;
  const CorrectionReach r = correctionReach(corrected, 3);
  for (const char* name : {"left_wrist", "left_elbow", "left_shoulder", "left_collar"})
    EXPECT_TRUE(r.turns[static_cast<std::size_t>(*smplJointIndex(name))]) << name;
  for (const char* name : {"pelvis", "spine3", "right_elbow", "left_hand"})
    EXPECT_FALSE(r.turns[static_cast<std::size_t>(*smplJointIndex(name))]) << name;
  for (const char* name : {"left_wrist", "left_elbow", "left_shoulder"})
    EXPECT_TRUE(r.moves[static_cast<std::size_t>(*smplJointIndex(name))]) << name;
  for (const char* name :
       {"left_collar", "left_hand", "neck", "pelvis", "right_wrist", "left_knee"})
    EXPECT_FALSE(r.moves[static_cast<std::size_t>(*smplJointIndex(name))]) << name;
  EXPECT_TRUE(r.follows[static_cast<std::size_t>(*smplJointIndex("left_hand"))]);
  EXPECT_FALSE(r.follows[static_cast<std::size_t>(*smplJointIndex("left_elbow"))]);
  corrected.fill(false);
  corrected[0] = true;  // the pelvis: the whole body moves, nothing turns
  const CorrectionReach all = correctionReach(corrected, 3);
  for (int k = 0; k < kNumJoints; ++k) {
    EXPECT_TRUE(all.moves[static_cast<std::size_t>(k)]);
    EXPECT_FALSE(all.turns[static_cast<std::size_t>(k)]);
  }
}

TEST(Refit, WithoutCorrectionsTheBodyStays) {
  for (std::uint64_t seed : {11U, 12U, 13U}) {
    const PersonSample s = person(seed);
    const BodyParams engine = noisy(s.params, 0.05, seed);
    const BodyOutput before = openBody().forward(engine);
    const RefitResult r = refitBody(openBody(), &test::shippedPosePrior(), engine, {}, s.points,
                                    RefitOptions{}, RefitMode::kFinal);
    EXPECT_EQ(r.body.joints, before.joints)
        << "seed " << seed << ": a refit with no correction keeps the body";
    EXPECT_EQ(r.hypothesis, 0);
  }
}

TEST(Refit, ACorrectionMovesItsChainAndLeavesTheRest) {
  const PersonSample s = person(21);
  BodyParams engine = noisy(s.params, 0.03, 21);
  const int elbow = *smplJointIndex("left_elbow"), shoulder = *smplJointIndex("left_shoulder");
  engine.pose.row(elbow) += Eigen::RowVector3d(0.0, 0.7, 0.3);
  engine.pose.row(shoulder) += Eigen::RowVector3d(0.3, 0.0, -0.4);
  const BodyOutput before = openBody().forward(engine);
  const int wrist = *smplJointIndex("left_wrist");
  ASSERT_GT((before.joints.row(wrist) - s.joints.row(wrist)).norm(), 0.15)
      << "the wrist starts wrong";
  Corrections c;
  c.set[static_cast<std::size_t>(wrist)] = true;
  c.positions.row(wrist) = s.joints.row(wrist);
  const RefitResult r = refitBody(openBody(), &test::shippedPosePrior(), engine, c, s.points,
                                  RefitOptions{}, RefitMode::kFinal);
  EXPECT_LT((r.body.joints.row(wrist) - s.joints.row(wrist)).norm(), 0.015)
      << "the corrected joint is met";
  const CorrectionReach reach = correctionReach(c.set, RefitOptions{}.chain_depth);
  double moved = 0;
  int n = 0;
  for (int k = 0; k < kNumJoints; ++k) {
    if (reach.moves[static_cast<std::size_t>(k)] || reach.follows[static_cast<std::size_t>(k)])
      continue;
    moved += (r.body.joints.row(k) - before.joints.row(k)).norm();
    ++n;
  }
  EXPECT_LT(moved / n, 0.015) << "the joints off the wrist's chain stay where the engine put them";
  EXPECT_LT(evalError(r.body.joints, s.joints), evalError(before.joints, s.joints));
  // The drag refit heads the same way from the body shown.
  const RefitResult d = refitBody(openBody(), &test::shippedPosePrior(), engine, c, s.points,
                                  RefitOptions{}, RefitMode::kDrag, &engine);
  EXPECT_LT((d.body.joints.row(wrist) - s.joints.row(wrist)).norm(),
            (before.joints.row(wrist) - s.joints.row(wrist)).norm() / 2);
}

// A body turned 180 degrees about the vertical (a front/back flip): at most three perfect
// corrections (the worst evaluation joint each time) bring it within 2 cm of the refit of the
// unturned body.
TEST(Refit, ATurnedBodyIsFixedByThreeCorrections) {
  for (std::uint64_t seed : {31U, 32U, 33U}) {
    const PersonSample s = person(seed);
    const BodyParams engine = noisy(s.params, 0.03, seed);
    const RefitResult unturned = refitBody(openBody(), &test::shippedPosePrior(), engine, {},
                                           s.points, RefitOptions{}, RefitMode::kFinal);
    const BodyParams turned = turnedAboutVertical(openBody(), engine, false);
    ASSERT_GT(evalError(openBody().forward(turned).joints, s.joints), 0.1);
    Corrections c;
    JointPositions shown = openBody().forward(turned).joints;
    RefitResult r;
    int steps = 0;
    for (; steps < 3 && evalError(shown, unturned.body.joints) > 0.02; ++steps) {
      int worst = -1;
      double worst_error = -1;
      for (const int k : kEvalJoints) {
        const double e = (shown.row(k) - s.joints.row(k)).norm();
        if (!c.set[static_cast<std::size_t>(k)] && e > worst_error) {
          worst_error = e;
          worst = k;
        }
      }
      c.set[static_cast<std::size_t>(worst)] = true;
      c.positions.row(worst) = s.joints.row(worst);
      r = refitBody(openBody(), &test::shippedPosePrior(), turned, c, s.points, RefitOptions{},
                    RefitMode::kFinal);
      shown = r.body.joints;
    }
    EXPECT_LE(evalError(shown, unturned.body.joints), 0.02)
        << "seed " << seed << " after " << steps << " corrections (hypothesis " << r.hypothesis
        << ")";
  }
}

TEST(Refit, TurningTwiceGivesTheBodyBack) {
  const PersonSample s = person(41);
  for (const bool mirror : {false, true}) {
    const BodyParams once = turnedAboutVertical(openBody(), s.params, mirror);
    const BodyParams twice = turnedAboutVertical(openBody(), once, mirror);
    EXPECT_LT(evalError(openBody().forward(twice).joints, s.joints), 1e-6) << mirror;
    // The root joint stays where it was.
    EXPECT_LT((openBody().forward(once).joints.row(0) - s.joints.row(0)).norm(), 1e-9) << mirror;
  }
  // Turned and mirrored: the limbs keep their sides in space, front and back swap.
  const BodyOutput m = openBody().forward(turnedAboutVertical(openBody(), s.params, true));
  const int lw = *smplJointIndex("left_wrist"), rw = *smplJointIndex("right_wrist");
  EXPECT_LT((m.joints.row(rw) - s.joints.row(lw)).norm(), 0.25);
}

TEST(Refit, OptionsRoundTripAndBadOnesAreNamed) {
  RefitOptions o;
  o.chain_depth = 2;
  o.fit.rounds = 5;
  EXPECT_EQ(refitOptionsFromJson(toJson(o), "test"), o);
  nlohmann::json bad = toJson(o);
  bad["user_sigma_m"] = -1;
  try {
    refitOptionsFromJson(bad, "refit.json");
    FAIL() << "accepted a negative sigma";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("user_sigma_m"), std::string::npos) << e.what();
  }
  Corrections c;
  c.set[3] = true;
  c.positions(3, 0) = std::nan("");
  const PersonSample s = person(51);
  EXPECT_THROW(refitBody(openBody(), nullptr, s.params, c, s.points, o, RefitMode::kFinal),
               InputError);
}

}  // namespace
}  // namespace hmr

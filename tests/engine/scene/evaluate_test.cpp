// evaluateFrame against answers worked out by hand: greedy nearest matching within 0.6 m
// (horizontal distance), distance bands with the closing edge included, the 50-point minimum,
// false positives, and body errors of translated bodies (a pure shift of d moves every joint
// and vertex by d: MPJPE = MPVPE = d, PA-MPJPE = 0).
#include <gtest/gtest.h>

#include "hmr/scene/batch.h"
#include "shared_assets.h"

namespace hmr {
namespace {

using test::openBody;

PersonAnnotation boxTruth(int id, double x, double y, int num_points) {
  PersonAnnotation a;
  a.id = id;
  a.box = Box3{Eigen::Vector3d(x, y, 0), Eigen::Vector3d(0.6, 0.6, 1.8), 0};
  a.num_points = num_points;
  return a;
}

PersonAnnotation bodyTruth(int id, const Eigen::Vector3d& transl) {
  PersonAnnotation a;
  a.id = id;
  BodyParams p;
  p.transl = transl;
  a.params = p;
  // A box far from the body: the evaluation must place the person at the body's pelvis.
  a.box = Box3{Eigen::Vector3d(29, 29, 0), Eigen::Vector3d(0.6, 0.6, 1.8), 0};
  return a;
}

PersonResult prediction(const Eigen::Vector3d& at) {
  PersonResult p;
  p.box.center = at;
  return p;
}

Eigen::Vector3d pelvis(const PersonAnnotation& a) {
  return openBody().forward(*a.params).joints.row(0).transpose();
}

TEST(Evaluate, MatchingBandsMinimumPointsAndBodyErrorsByHand) {
  const BatchOptions options;  // eval_min_points 50, eval_max_distance_m 30: bands of 10 m
  ASSERT_EQ(options.eval_min_points, 50);
  ASSERT_EQ(options.eval_max_distance_m, 30);
  Evaluation eval;

  // Frame 1: boxes only.
  const std::vector<PersonAnnotation> truth1 = {
      boxTruth(1, 5, 0, 100),   // 5 m, band 0-10
      boxTruth(2, 15, 0, 49),   // one point short of the minimum: not eligible
      boxTruth(3, 15, 3, 50),   // exactly the minimum: eligible; 15.30 m, band 10-20
      boxTruth(4, 0, 25, -1),   // count unknown: eligible; band 20-30, never found
      boxTruth(5, 30, 0, 200),  // exactly 30 m: the last band includes its closing edge
      boxTruth(6, 31, 0, 200),  // beyond 30 m: not eligible
      boxTruth(7, 10, 0, 60),   // exactly 10 m: band 10-20 (bands are [from, to))
  };
  FrameResult r1;
  r1.persons = {
      prediction({5.5, 0, 7}),     // T1 at 0.5 m (height is ignored)
      prediction({15, 0.59, 0}),   // T2 at 0.59 m: matched, so no false positive
      prediction({15, 2.8, 0}),    // T3 at 0.2 m, but P4 is closer to it: a false positive
      prediction({15.1, 3.1, 0}),  // T3 at 0.141 m: wins T3
      prediction({30.3, 0, 0}),    // T5 at 0.3 m (T6 at 0.7 m: too far)
      prediction({20, -10, 0}),    // nobody: a false positive
      prediction({10.61, 0, 0}),   // T7 at 0.61 m: too far, a false positive
  };
  evaluateFrame(r1, truth1, openBody(), options, eval);
  ASSERT_EQ(eval.bands.size(), 3u);
  EXPECT_EQ(eval.frames, 1);
  EXPECT_EQ(eval.truth_persons, 7);
  EXPECT_EQ(eval.predictions, 7);
  EXPECT_EQ(eval.false_positives, 3);
  EXPECT_EQ(eval.bands[0].persons, 1);  // T1
  EXPECT_EQ(eval.bands[0].found, 1);
  EXPECT_EQ(eval.bands[1].persons, 2);  // T3 found, T7 not
  EXPECT_EQ(eval.bands[1].found, 1);
  EXPECT_EQ(eval.bands[2].persons, 2);  // T4 not found, T5 found
  EXPECT_EQ(eval.bands[2].found, 1);
  EXPECT_EQ(eval.bodies, 0);

  // Frame 2: true bodies. The fits are the true bodies shifted by 5 cm and 10 cm.
  const std::vector<PersonAnnotation> truth2 = {
      bodyTruth(8, {5, 0, 0}), bodyTruth(9, {-15, 0, 0}),
      boxTruth(10, 0, -5, 80),   // no body: found, but no body error
      bodyTruth(11, {0, 6, 0}),  // its match is not reconstructed: found, no body error
  };
  const Eigen::Vector3d p8 = pelvis(truth2[0]), p9 = pelvis(truth2[1]), p11 = pelvis(truth2[3]);
  // (The rest pelvis is within a metre of the translation: bands 0-10, 10-20, 0-10.)
  ASSERT_LT(p8.head<2>().norm(), 10);
  ASSERT_GE(p9.head<2>().norm(), 10);
  ASSERT_LT(p9.head<2>().norm(), 20);
  ASSERT_LT(p11.head<2>().norm(), 10);
  FrameResult r2;
  PersonResult f8 = prediction(p8 + Eigen::Vector3d(0.1, 0, 0));
  f8.reconstructed = true;
  f8.params = *truth2[0].params;
  f8.params.transl += Eigen::Vector3d(0.03, 0.04, 0);  // 5 cm
  PersonResult f9 = prediction(p9 + Eigen::Vector3d(0, 0.2, 0));
  f9.reconstructed = true;
  f9.params = *truth2[1].params;
  f9.params.transl += Eigen::Vector3d(0, 0, 0.1);  // 10 cm
  PersonResult f10 = prediction({0, -5, 0});
  f10.reconstructed = true;
  PersonResult f11 = prediction(p11);
  r2.persons = {f8, f9, f10, f11};
  evaluateFrame(r2, truth2, openBody(), options, eval);
  EXPECT_EQ(eval.frames, 2);
  EXPECT_EQ(eval.truth_persons, 11);
  EXPECT_EQ(eval.predictions, 11);
  EXPECT_EQ(eval.false_positives, 3);
  EXPECT_EQ(eval.bands[0].persons, 4);  // + T8, T10, T11
  EXPECT_EQ(eval.bands[0].found, 4);
  EXPECT_EQ(eval.bands[1].persons, 3);  // + T9
  EXPECT_EQ(eval.bands[1].found, 2);
  EXPECT_EQ(eval.bands[2].persons, 2);
  EXPECT_EQ(eval.bands[2].found, 1);
  EXPECT_EQ(eval.eligible(), 9);
  EXPECT_EQ(eval.found(), 7);
  EXPECT_EQ(eval.bodies, 2);
  EXPECT_NEAR(eval.mpjpe_m, 0.075, 1e-9);  // (5 + 10) / 2 cm
  EXPECT_NEAR(eval.mpvpe_m, 0.075, 1e-9);
  EXPECT_NEAR(eval.pa_mpjpe_m, 0, 1e-6);  // a shift is removed by the alignment
}

}  // namespace
}  // namespace hmr

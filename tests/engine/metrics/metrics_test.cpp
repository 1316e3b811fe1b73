#include "hmr/metrics/metrics.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "hmr/core/error.h"
#include "synthetic_model.h"
#include "test_util.h"

namespace hmr {
namespace {

Points3 randomPoints(int n, unsigned seed) {
  std::srand(seed);
  return Points3::Random(n, 3);
}

TEST(Metrics, MpjpeAndMpvpeAreMeanDistances) {
  const Points3 g = randomPoints(15, 1);
  Points3 p = g;
  p.col(0).array() += 0.03;
  p.col(1).array() += 0.04;  // every point 5 cm away
  EXPECT_NEAR(mpjpe(p, g), 0.05, 1e-12);
  EXPECT_NEAR(mpvpe(p, g), 0.05, 1e-12);
  p.row(0) = g.row(0);  // one exact point
  EXPECT_NEAR(mpjpe(p, g), 0.05 * 14 / 15, 1e-12);
}

TEST(Metrics, PaMpjpeIgnoresSimilarityTransforms) {
  const Points3 g = randomPoints(15, 2);
  const Eigen::Matrix3d r =
      Eigen::AngleAxisd(1.1, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  const Points3 p = ((2.5 * g * r.transpose()).rowwise() + Eigen::RowVector3d(1, -2, 3));
  EXPECT_GT(mpjpe(p, g), 0.5);
  EXPECT_NEAR(paMpjpe(p, g), 0.0, 1e-12);
  const SimilarityTransform t = alignSimilarity(p, g);
  EXPECT_NEAR(t.scale, 1 / 2.5, 1e-12);
  EXPECT_TRUE(test::IsNearRotation(t.rotation, r.transpose(), 1e-12));
}

TEST(Metrics, PaMpjpeNeverReflects) {
  const Points3 g = randomPoints(20, 3);
  Points3 mirrored = g;
  mirrored.col(0) *= -1;  // a reflection cannot be undone by a rotation
  const SimilarityTransform t = alignSimilarity(mirrored, g);
  EXPECT_NEAR(t.rotation.determinant(), 1.0, 1e-12);
  EXPECT_GT(paMpjpe(mirrored, g), 0.05);
}

TEST(Metrics, MpereOfAScaledMeshIsScaleMinusOne) {
  const test::SimpleMesh sphere = test::icosphere(2);
  for (const double s : {0.5, 1.0, 1.3}) {
    const MpereResult r = mpere(s * sphere.vertices, sphere.vertices, sphere.faces);
    EXPECT_NEAR(r.value, std::abs(s - 1), 1e-12);
    EXPECT_EQ(r.faces_measured, sphere.faces.rows());
  }
  // Rigid motion keeps every edge length.
  const Eigen::Matrix3d rot = Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitY()).toRotationMatrix();
  EXPECT_NEAR(mpere(sphere.vertices * rot.transpose(), sphere.vertices, sphere.faces).value, 0.0,
              1e-12);
}

TEST(Metrics, MpereByHandOnOneTriangle) {
  Points3 g(3, 3), p(3, 3);
  g << 0, 0, 0, 1, 0, 0, 0, 1, 0;  // edges 1, sqrt 2, 1
  p << 0, 0, 0, 2, 0, 0, 0, 1, 0;  // edges 2, sqrt 5, 1
  Faces3 f(1, 3);
  f << 0, 1, 2;
  const double expected = (1.0 + (std::sqrt(5.0) - std::sqrt(2.0)) / std::sqrt(2.0) + 0.0) / 3.0;
  EXPECT_NEAR(mpere(p, g, f).value, expected, 1e-12);
}

TEST(Metrics, ZeroLengthGroundTruthEdgesAreReportedNotDividedBy) {
  Points3 g(4, 3), p(4, 3);
  g << 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 0;  // vertex 3 coincides with vertex 0
  p = 1.1 * g;
  p.row(3) << 0.1, 0, 0;
  Faces3 f(2, 3);
  f << 0, 1, 2, 0, 3, 1;
  const MpereResult r = mpere(p, g, f);
  EXPECT_EQ(r.faces_measured, 1);
  EXPECT_EQ(r.faces_skipped, 1);
  EXPECT_EQ(r.zero_length_edges, (std::vector<int>{0, 3}));
  EXPECT_NEAR(r.value, 0.1, 1e-12);
  EXPECT_TRUE(std::isfinite(r.value));
  EXPECT_TRUE(std::isnan(perFaceEdgeError(p, g, f)[1]));
}

TEST(Metrics, MismatchedInputsAreErrors) {
  EXPECT_THROW(mpjpe(Points3::Zero(3, 3), Points3::Zero(4, 3)), InputError);
  EXPECT_THROW(paMpjpe(Points3::Zero(0, 3), Points3::Zero(0, 3)), InputError);
  Faces3 f(1, 3);
  f << 0, 1, 5;
  EXPECT_THROW(mpere(Points3::Zero(3, 3), Points3::Zero(3, 3), f), InputError);
}

}  // namespace
}  // namespace hmr

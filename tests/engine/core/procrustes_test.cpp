#include "hmr/core/procrustes.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <vector>

namespace hmr {
namespace {

// H = sum_i w_i (a_i - mean a)(b_i - mean b)^T.
Eigen::Matrix3d covariance(const std::vector<Eigen::Vector3d>& a,
                           const std::vector<Eigen::Vector3d>& b, const std::vector<double>& w) {
  Eigen::Vector3d ma = Eigen::Vector3d::Zero(), mb = Eigen::Vector3d::Zero();
  double sw = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    ma += w[i] * a[i];
    mb += w[i] * b[i];
    sw += w[i];
  }
  ma /= sw;
  mb /= sw;
  Eigen::Matrix3d h = Eigen::Matrix3d::Zero();
  for (std::size_t i = 0; i < a.size(); ++i) h += w[i] * (a[i] - ma) * (b[i] - mb).transpose();
  return h;
}

const std::vector<Eigen::Vector3d> kPoints = {
    {0.1, 0.2, 0.3}, {1.0, -0.4, 0.2}, {-0.7, 0.9, 0.5}, {0.3, 0.3, -1.1}, {0.8, 0.6, 0.9}};

TEST(Procrustes, RecoversAWeightedRotation) {
  const Eigen::Matrix3d r =
      Eigen::AngleAxisd(1.1, Eigen::Vector3d(0.3, -0.5, 0.8).normalized()).toRotationMatrix();
  std::vector<Eigen::Vector3d> moved;
  for (const auto& p : kPoints) moved.push_back(r * p + Eigen::Vector3d(2, -1, 0.5));
  moved[4] += Eigen::Vector3d(5, 5, 5);  // an outlier, weighted out
  const Eigen::Matrix3d fit = procrustesRotation(covariance(kPoints, moved, {1, 2, 0.5, 1, 0}));
  EXPECT_LT((fit - r).norm(), 1e-9);
}

TEST(Procrustes, NeverReturnsAReflection) {
  // The best orthogonal map is a mirror (z -> -z); the answer is still a rotation.
  std::vector<Eigen::Vector3d> mirrored;
  for (const auto& p : kPoints) mirrored.emplace_back(p.x(), p.y(), -p.z());
  const Eigen::Matrix3d fit = procrustesRotation(covariance(kPoints, mirrored, {1, 1, 1, 1, 1}));
  EXPECT_NEAR(fit.determinant(), 1.0, 1e-9);
  EXPECT_LT((fit * fit.transpose() - Eigen::Matrix3d::Identity()).norm(), 1e-9);
}

}  // namespace
}  // namespace hmr

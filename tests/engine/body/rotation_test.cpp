#include "hmr/body/rotation.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <numbers>
#include <random>

#include "test_util.h"

namespace hmr {
namespace {

TEST(Rotation, AxisAngleRoundTripOverTheWholeRange) {
  std::mt19937 rng(3);
  std::normal_distribution<double> n;
  for (int i = 0; i < 500; ++i) {
    Eigen::Vector3d axis(n(rng), n(rng), n(rng));
    axis.normalize();
    const double angle = (i % 50 == 0)
                             ? std::numbers::pi - 1e-9
                             : std::uniform_real_distribution<double>(0, std::numbers::pi)(rng);
    const Eigen::Matrix3d r = axisAngleToMatrix(angle * axis);
    EXPECT_TRUE(r.isUnitary(1e-12));
    EXPECT_NEAR(r.determinant(), 1.0, 1e-12);
    EXPECT_TRUE(test::IsNearRotation(axisAngleToMatrix(matrixToAxisAngle(r)), r, 1e-7));
  }
}

TEST(Rotation, SmallAnglesAndKnownValues) {
  EXPECT_TRUE(axisAngleToMatrix(Eigen::Vector3d::Zero()).isIdentity());
  const Eigen::Matrix3d rz = axisAngleToMatrix(Eigen::Vector3d(0, 0, std::numbers::pi / 2));
  EXPECT_TRUE((rz * Eigen::Vector3d::UnitX()).isApprox(Eigen::Vector3d::UnitY(), 1e-12));
  const Eigen::Vector3d tiny(1e-14, -2e-14, 3e-14);
  EXPECT_TRUE(matrixToAxisAngle(axisAngleToMatrix(tiny)).isApprox(tiny, 1e-6) ||
              matrixToAxisAngle(axisAngleToMatrix(tiny)).norm() < 1e-13);
  EXPECT_NEAR(rotationAngleBetween(Eigen::Matrix3d::Identity(), rz), std::numbers::pi / 2, 1e-12);
  const Eigen::Matrix3d between =
      rotationBetween(Eigen::Vector3d::UnitX(), Eigen::Vector3d(0, -1, 0));
  EXPECT_TRUE((between * Eigen::Vector3d::UnitX()).isApprox(Eigen::Vector3d(0, -1, 0), 1e-12));
}

}  // namespace
}  // namespace hmr

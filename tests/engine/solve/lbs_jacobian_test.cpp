// The analytic Jacobians of the forward pass against central finite differences.
#include "hmr/solve/lbs_jacobian.h"

#include <gtest/gtest.h>

#include <random>

#include "hmr/body/model_npz.h"
#include "hmr/core/random.h"

namespace hmr {
namespace {

TEST(LbsJacobian, MatchesFiniteDifferences) {
  const BodyModel model = loadBodyModel(HMR_TEST_MODEL);
  LbsLinearization lin(model);
  std::mt19937_64 rng(3);
  BodyParams p;
  for (int i = 0; i < p.pose.size(); ++i) p.pose.data()[i] = gaussian(rng, 0.4);
  for (int b = 0; b < 10; ++b) p.betas[b] = gaussian(rng, 1.0);
  p.transl << 0.3, -0.2, 4.0;
  lin.setState(p);
  const int n = lin.numParams();
  const double h = 1e-6;
  Eigen::Matrix<double, 3, Eigen::Dynamic> jac(3, n), unused(3, n);
  for (const int i : {0, 1500, 3333, 5000, 6888}) {  // vertices on different body parts
    lin.vertex(i, jac);
    for (int c = 0; c < n; ++c) {
      const Eigen::VectorXd step = Eigen::VectorXd::Unit(n, c) * h;
      LbsLinearization plus(model), minus(model);
      plus.setState(lin.retract(p, step));
      minus.setState(lin.retract(p, -step));
      const Eigen::Vector3d fd = (plus.vertex(i, unused) - minus.vertex(i, unused)) / (2 * h);
      ASSERT_TRUE(fd.isApprox(jac.col(c), 1e-5) || (fd - jac.col(c)).norm() < 1e-7)
          << "vertex " << i << " parameter " << c << ": analytic " << jac.col(c).transpose() << " vs " << fd.transpose();
    }
  }
  for (const int k : {0, 4, 15, 22}) {
    lin.joint(k, jac);
    for (int c = 0; c < n; ++c) {
      const Eigen::VectorXd step = Eigen::VectorXd::Unit(n, c) * h;
      LbsLinearization plus(model), minus(model);
      plus.setState(lin.retract(p, step));
      minus.setState(lin.retract(p, -step));
      const Eigen::Vector3d fd = (plus.joint(k, unused) - minus.joint(k, unused)) / (2 * h);
      ASSERT_TRUE(fd.isApprox(jac.col(c), 1e-5) || (fd - jac.col(c)).norm() < 1e-7)
          << "joint " << k << " parameter " << c << ": analytic " << jac.col(c).transpose() << " vs " << fd.transpose();
    }
  }
}

}  // namespace
}  // namespace hmr

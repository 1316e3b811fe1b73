// The analytic Jacobians of the forward pass against central finite differences.
#include "hmr/solve/lbs_jacobian.h"

#include <gtest/gtest.h>

#include <functional>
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
  // `eval(lin, jacobian)` is a vertex or a joint; compare its Jacobian with central differences.
  auto check = [&](const std::string& what,
                   const std::function<Eigen::Vector3d(
                       LbsLinearization&, Eigen::Matrix<double, 3, Eigen::Dynamic>&)>& eval) {
    eval(lin, jac);
    for (int c = 0; c < n; ++c) {
      const Eigen::VectorXd step = Eigen::VectorXd::Unit(n, c) * h;
      LbsLinearization plus(model), minus(model);
      plus.setState(lin.retract(p, step));
      minus.setState(lin.retract(p, -step));
      const Eigen::Vector3d fd = (eval(plus, unused) - eval(minus, unused)) / (2 * h);
      ASSERT_TRUE(fd.isApprox(jac.col(c), 1e-5) || (fd - jac.col(c)).norm() < 1e-7)
          << what << " parameter " << c << ": analytic " << jac.col(c).transpose() << " vs "
          << fd.transpose();
    }
  };
  for (const int i : {0, 1500, 3333, 5000, 6888}) {  // vertices on different body parts
    check("vertex " + std::to_string(i),
          [i](LbsLinearization& l, auto& j) { return l.vertex(i, j); });
  }
  for (const int k : {0, 4, 15, 22}) {
    check("joint " + std::to_string(k),
          [k](LbsLinearization& l, auto& j) { return l.joint(k, j); });
  }
}

}  // namespace
}  // namespace hmr

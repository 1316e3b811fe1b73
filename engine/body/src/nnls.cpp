#include "nnls.h"

#include <Eigen/Dense>
#include <limits>
#include <vector>

namespace hmr::detail {

Eigen::VectorXd solveNnls(const Eigen::MatrixXd& a, const Eigen::VectorXd& b, int max_iterations) {
  const Eigen::Index n = a.cols();
  Eigen::VectorXd x = Eigen::VectorXd::Zero(n);
  std::vector<bool> passive(static_cast<std::size_t>(n), false);
  const Eigen::MatrixXd ata = a.transpose() * a;
  const Eigen::VectorXd atb = a.transpose() * b;
  const double tol = 1e-12 * (1.0 + atb.cwiseAbs().maxCoeff());

  auto solvePassive = [&](Eigen::VectorXd& z) {
    std::vector<Eigen::Index> idx;
    for (Eigen::Index i = 0; i < n; ++i) {
      if (passive[static_cast<std::size_t>(i)]) idx.push_back(i);
    }
    z.setZero(n);
    if (idx.empty()) return;
    const auto k = static_cast<Eigen::Index>(idx.size());
    Eigen::MatrixXd m(k, k);
    Eigen::VectorXd r(k);
    for (Eigen::Index i = 0; i < k; ++i) {
      r[i] = atb[idx[static_cast<std::size_t>(i)]];
      for (Eigen::Index j = 0; j < k; ++j)
        m(i, j) = ata(idx[static_cast<std::size_t>(i)], idx[static_cast<std::size_t>(j)]);
    }
    const Eigen::VectorXd s = m.ldlt().solve(r);
    for (Eigen::Index i = 0; i < k; ++i) z[idx[static_cast<std::size_t>(i)]] = s[i];
  };

  for (int iteration = 0; iteration < max_iterations; ++iteration) {
    const Eigen::VectorXd w = atb - ata * x;  // negative gradient
    Eigen::Index best = -1;
    double best_w = tol;
    for (Eigen::Index i = 0; i < n; ++i) {
      if (!passive[static_cast<std::size_t>(i)] && w[i] > best_w) {
        best_w = w[i];
        best = i;
      }
    }
    if (best < 0) break;  // KKT conditions hold
    passive[static_cast<std::size_t>(best)] = true;
    Eigen::VectorXd z;
    for (int inner = 0; inner < 100; ++inner) {
      solvePassive(z);
      bool feasible = true;
      for (Eigen::Index i = 0; i < n; ++i) {
        if (passive[static_cast<std::size_t>(i)] && z[i] <= 0) feasible = false;
      }
      if (feasible) break;
      double alpha = std::numeric_limits<double>::infinity();
      for (Eigen::Index i = 0; i < n; ++i) {
        if (passive[static_cast<std::size_t>(i)] && z[i] <= 0)
          alpha = std::min(alpha, x[i] / (x[i] - z[i]));
      }
      x += alpha * (z - x);
      for (Eigen::Index i = 0; i < n; ++i) {
        if (passive[static_cast<std::size_t>(i)] && x[i] <= 1e-14) {
          passive[static_cast<std::size_t>(i)] = false;
          x[i] = 0;
        }
      }
    }
    x = z.cwiseMax(0.0);
  }
  return x;
}

}  // namespace hmr::detail

#pragma once
// Non-negative least squares, min |A x - b| subject to x >= 0, by the Lawson-Hanson active-set
// method. Written here because Eigen 3.4.0 (Debian) has no NNLS module; used only to fit
// sparse, convex joint-regressor rows.
#include <Eigen/Core>

namespace hmr::detail {

Eigen::VectorXd solveNnls(const Eigen::MatrixXd& a, const Eigen::VectorXd& b,
                          int max_iterations = 500);

}  // namespace hmr::detail

#pragma once
// Shared geometric array types. Rows are points or faces; row-major so that an N x 3 block has
// the same memory layout as a C-order N x 3 .npy array. Units are metres unless a name says
// otherwise.
#include <Eigen/Core>

namespace hmr {

using Points3 = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;
using Faces3 = Eigen::Matrix<int, Eigen::Dynamic, 3, Eigen::RowMajor>;

}  // namespace hmr

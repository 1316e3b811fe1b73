#include "hmr/core/procrustes.h"

#include <Eigen/LU>
#include <Eigen/SVD>

namespace hmr {

Eigen::Matrix3d procrustesRotation(const Eigen::Matrix3d& h) {
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(h, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Vector3d d(1, 1, 1);
  if ((svd.matrixV() * svd.matrixU().transpose()).determinant() < 0) d[2] = -1;  // no reflection
  return svd.matrixV() * d.asDiagonal() * svd.matrixU().transpose();
}

}  // namespace hmr

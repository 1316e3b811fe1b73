#pragma once
// The rotation of a weighted rigid fit (Kabsch / orthogonal Procrustes), shared by MeshIK, the
// fit's initialisation and the PA-MPJPE alignment.
#include <Eigen/Core>

namespace hmr {

// argmin_R sum_i w_i |R a_i - b_i|^2 over proper rotations (det +1, never a reflection), from
// the weighted cross-covariance H = sum_i w_i a_i b_i^T of the centred points a_i (from) and
// b_i (to). trace(R H) is then the largest attainable sum_i w_i b_i . R a_i (the similarity
// scale's numerator).
Eigen::Matrix3d procrustesRotation(const Eigen::Matrix3d& h);

}  // namespace hmr

#pragma once
// A pose prior: a Gaussian mixture over the 69 body-pose axis-angle components (joints 1..23,
// SMPL local frames), as in SMPLify, trained by EM on motion-capture poses.
//   -log p(theta) ~ min_k [ 1/2 |L_k^T (theta - mu_k)|^2 - log w_k - log det L_k ]
// (L_k L_k^T = Sigma_k^-1). The fit uses the best component's whitened residual
// L_k^T (theta - mu_k), a least-squares term. Stored as an .npz (weights K, means K x 69,
// precision_cholesky K x 69 x 69); `hmr train-pose-prior` makes resources/pose_prior.npz.
#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <vector>

#include "hmr/core/progress.h"

namespace hmr {

inline constexpr int kBodyPoseDims = 69;

class PosePrior {
 public:
  // EM with k-means++ initialisation (deterministic for a seed); covariances get `floor` added
  // on the diagonal (radians^2).
  static PosePrior train(const std::vector<Eigen::VectorXd>& poses, int components,
                         std::uint64_t seed, int iterations = 40, double floor = 1e-3,
                         const ProgressCallback& progress = {});
  static PosePrior load(const std::filesystem::path& path);  // hmr::InputError naming the file
  void save(const std::filesystem::path& path) const;

  int numComponents() const { return static_cast<int>(weights_.size()); }
  double weight(int component) const { return weights_[static_cast<std::size_t>(component)]; }
  const Eigen::VectorXd& mean(int component) const {
    return means_[static_cast<std::size_t>(component)];
  }
  // The component with the lowest cost for `pose` (69 values), and that cost.
  int bestComponent(const Eigen::VectorXd& pose, double* cost = nullptr) const;
  Eigen::VectorXd whitened(const Eigen::VectorXd& pose, int component) const;  // L^T (theta - mu)
  const Eigen::MatrixXd& precisionCholesky(int component) const {
    return chol_[static_cast<std::size_t>(component)];
  }
  double meanLogLikelihood(const std::vector<Eigen::VectorXd>& poses) const;

 private:
  std::vector<double> weights_;
  std::vector<Eigen::VectorXd> means_;
  std::vector<Eigen::MatrixXd> chol_;  // lower-triangular L, L L^T = precision
  std::vector<double> log_norm_;       // log w + log det L - d/2 log 2 pi
  void finish();
};

}  // namespace hmr

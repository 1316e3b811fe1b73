#include "hmr/solve/pose_prior.h"

#include <fmt/format.h>

#include <Eigen/Dense>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>

#include "hmr/core/error.h"
#include "hmr/core/random.h"
#include "hmr/io/npy.h"

namespace hmr {
namespace {

// Lower-triangular L with L L^T = inverse(cov).
Eigen::MatrixXd choleskyOfInverse(const Eigen::MatrixXd& cov) {
  const Eigen::MatrixXd precision =
      cov.llt().solve(Eigen::MatrixXd::Identity(cov.rows(), cov.cols()));
  return precision.llt().matrixL();
}

}  // namespace

void PosePrior::finish() {
  log_norm_.clear();
  for (std::size_t k = 0; k < weights_.size(); ++k) {
    const double log_det = chol_[k].diagonal().array().log().sum();
    log_norm_.push_back(std::log(weights_[k]) + log_det -
                        0.5 * kBodyPoseDims * std::log(2 * std::numbers::pi));
  }
}

int PosePrior::bestComponent(const Eigen::VectorXd& pose, double* cost) const {
  int best = 0;
  double best_cost = std::numeric_limits<double>::infinity();
  for (int k = 0; k < numComponents(); ++k) {
    const double c = 0.5 * whitened(pose, k).squaredNorm() - log_norm_[static_cast<std::size_t>(k)];
    if (c < best_cost) {
      best_cost = c;
      best = k;
    }
  }
  if (cost != nullptr) *cost = best_cost;
  return best;
}

Eigen::VectorXd PosePrior::whitened(const Eigen::VectorXd& pose, int k) const {
  return chol_[static_cast<std::size_t>(k)].transpose() *
         (pose - means_[static_cast<std::size_t>(k)]);
}

double PosePrior::meanLogLikelihood(const std::vector<Eigen::VectorXd>& poses) const {
  double sum = 0;
  for (const auto& p : poses) {
    double best = -std::numeric_limits<double>::infinity(), total = 0;
    std::vector<double> l(weights_.size());
    for (int k = 0; k < numComponents(); ++k) {
      l[static_cast<std::size_t>(k)] =
          log_norm_[static_cast<std::size_t>(k)] - 0.5 * whitened(p, k).squaredNorm();
      best = std::max(best, l[static_cast<std::size_t>(k)]);
    }
    for (const double x : l) total += std::exp(x - best);
    sum += best + std::log(total);
  }
  return sum / static_cast<double>(poses.size());
}

PosePrior PosePrior::train(const std::vector<Eigen::VectorXd>& poses, int components,
                           std::uint64_t seed, int iterations, double floor,
                           const ProgressCallback& progress) {
  const auto n = static_cast<int>(poses.size());
  if (components < 1 || n < components * 10) {
    throw InputError(
        fmt::format("pose prior: {} poses are too few for {} components", n, components));
  }
  for (const auto& p : poses) {
    if (p.size() != kBodyPoseDims || !p.allFinite())
      throw InputError("pose prior: every pose needs 69 finite values");
  }
  std::mt19937_64 rng(seed);
  // k-means++ seeding, then a few Lloyd steps.
  std::vector<Eigen::VectorXd> centres{
      poses[static_cast<std::size_t>(rng() % static_cast<std::uint64_t>(n))]};
  std::vector<double> d2(static_cast<std::size_t>(n), std::numeric_limits<double>::infinity());
  while (static_cast<int>(centres.size()) < components) {
    double total = 0;
    for (int i = 0; i < n; ++i) {
      d2[static_cast<std::size_t>(i)] =
          std::min(d2[static_cast<std::size_t>(i)],
                   (poses[static_cast<std::size_t>(i)] - centres.back()).squaredNorm());
      total += d2[static_cast<std::size_t>(i)];
    }
    double pick = uniformIn(rng, 0, total);
    int chosen = n - 1;
    for (int i = 0; i < n; ++i) {
      pick -= d2[static_cast<std::size_t>(i)];
      if (pick <= 0) {
        chosen = i;
        break;
      }
    }
    centres.push_back(poses[static_cast<std::size_t>(chosen)]);
  }
  const auto kk = static_cast<std::size_t>(components);
  Eigen::MatrixXd resp = Eigen::MatrixXd::Zero(n, components);
  for (int lloyd = 0; lloyd < 10; ++lloyd) {
    resp.setZero();
    for (int i = 0; i < n; ++i) {
      int best = 0;
      for (int k = 1; k < components; ++k) {
        if ((poses[static_cast<std::size_t>(i)] - centres[static_cast<std::size_t>(k)])
                .squaredNorm() <
            (poses[static_cast<std::size_t>(i)] - centres[static_cast<std::size_t>(best)])
                .squaredNorm())
          best = k;
      }
      resp(i, best) = 1;
    }
    for (std::size_t k = 0; k < kk; ++k) {
      Eigen::VectorXd sum = Eigen::VectorXd::Zero(kBodyPoseDims);
      double count = 0;
      for (int i = 0; i < n; ++i) {
        sum += resp(i, static_cast<Eigen::Index>(k)) * poses[static_cast<std::size_t>(i)];
        count += resp(i, static_cast<Eigen::Index>(k));
      }
      if (count > 0) centres[k] = sum / count;
    }
  }
  PosePrior prior;
  prior.weights_.assign(kk, 1.0 / components);
  prior.means_ = centres;
  prior.chol_.assign(kk, Eigen::MatrixXd::Identity(kBodyPoseDims, kBodyPoseDims));
  Eigen::MatrixXd x(n, kBodyPoseDims);
  for (int i = 0; i < n; ++i) x.row(i) = poses[static_cast<std::size_t>(i)].transpose();
  for (int it = 0; it <= iterations; ++it) {
    // M step (the first from the k-means assignment), then E step.
    for (std::size_t k = 0; k < kk; ++k) {
      const Eigen::VectorXd r = resp.col(static_cast<Eigen::Index>(k));
      const double nk = std::max(r.sum(), 1e-9);
      prior.weights_[k] = nk / n;
      prior.means_[k] = (x.transpose() * r) / nk;
      const Eigen::MatrixXd centred = x.rowwise() - prior.means_[k].transpose();
      Eigen::MatrixXd cov = (centred.transpose() * r.asDiagonal() * centred) / nk;
      cov.diagonal().array() += floor;
      prior.chol_[k] = choleskyOfInverse(cov);
    }
    prior.finish();
    if (it == iterations) break;
    for (int i = 0; i < n; ++i) {
      Eigen::VectorXd l(components);
      for (int k = 0; k < components; ++k)
        l[k] = prior.log_norm_[static_cast<std::size_t>(k)] -
               0.5 * prior.whitened(poses[static_cast<std::size_t>(i)], k).squaredNorm();
      const double m = l.maxCoeff();
      const Eigen::VectorXd e = (l.array() - m).exp();
      resp.row(i) = (e / e.sum()).transpose();
    }
    if (progress &&
        !progress(Progress{static_cast<std::size_t>(it + 1), static_cast<std::size_t>(iterations),
                           "training the pose prior"})) {
      throw Error("cancelled");
    }
  }
  return prior;
}

PosePrior PosePrior::load(const std::filesystem::path& path) {
  const NpzArchive a = readNpz(path);
  const std::string file = path.string();
  auto need = [&](const char* key) -> const NpyArray& {
    return requireKey(a, key, file, "a pose prior has weights, means, precision_cholesky");
  };
  const NpyArray& w = need("weights");
  const NpyArray& m = need("means");
  const NpyArray& c = need("precision_cholesky");
  if (w.shape.size() != 1 || w.shape[0] == 0 ||
      m.shape != std::vector<std::size_t>{w.shape[0], 69} ||
      c.shape != std::vector<std::size_t>{w.shape[0], 69, 69}) {
    throw InputError(file +
                     ": pose prior arrays have inconsistent shapes (K, K x 69, K x 69 x 69)");
  }
  const auto wv = w.values<double>(), mv = m.values<double>(), cv = c.values<double>();
  PosePrior prior;
  for (std::size_t k = 0; k < w.shape[0]; ++k) {
    if (!(wv[k] > 0))
      throw InputError(fmt::format("{}: component {} has a non-positive weight", file, k));
    prior.weights_.push_back(wv[k]);
    prior.means_.push_back(Eigen::Map<const Eigen::VectorXd>(mv.data() + 69 * k, 69));
    Eigen::MatrixXd l(69, 69);
    for (int r = 0; r < 69; ++r)
      for (int q = 0; q < 69; ++q) l(r, q) = cv[k * 69 * 69 + static_cast<std::size_t>(r * 69 + q)];
    if (!(l.diagonal().array() > 0).all())
      throw InputError(
          fmt::format("{}: component {} has a non-positive Cholesky diagonal", file, k));
    prior.chol_.push_back(l);
  }
  prior.finish();
  return prior;
}

void PosePrior::save(const std::filesystem::path& path) const {
  const std::size_t k = weights_.size();
  std::vector<double> m, c;
  for (std::size_t i = 0; i < k; ++i) {
    m.insert(m.end(), means_[i].data(), means_[i].data() + 69);
    for (int r = 0; r < 69; ++r)
      for (int q = 0; q < 69; ++q) c.push_back(chol_[i](r, q));
  }
  NpzArchive a;
  a["weights"] = NpyArray::fromValues<double>({k}, weights_);
  a["means"] = NpyArray::fromValues<double>({k, 69}, m);
  a["precision_cholesky"] = NpyArray::fromValues<double>({k, 69, 69}, c);
  writeNpz(path, a, true);
}

}  // namespace hmr

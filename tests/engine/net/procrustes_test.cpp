// The differentiable Procrustes of the libtorch MeshIK: the rotation it returns, its gradient
// against torch's own SVD backward where that one is well defined (distinct singular values),
// and finite gradients where that one is not (repeated or zero singular values, which an
// untrained mesh produces: the cause of the non-finite end-to-end steps of the first runs).
#include <gtest/gtest.h>

#include "network.h"

namespace hmr::net {
namespace {

using torch::indexing::Slice;

// R = V D U^T through torch's SVD and its own backward.
torch::Tensor svdProcrustes(const torch::Tensor& h) {
  auto [u, s, vh] = torch::linalg_svd(h, false, c10::nullopt);
  const torch::Tensor v = vh.transpose(1, 2);
  torch::Tensor d;
  {
    torch::NoGradGuard guard;
    d = torch::sign(torch::linalg_det(torch::matmul(v, u.transpose(1, 2))));
  }
  const torch::Tensor diag = torch::stack({torch::ones_like(d), torch::ones_like(d), d}, 1);
  return torch::matmul(v * diag.unsqueeze(1), u.transpose(1, 2));
}

torch::Tensor gradOf(torch::Tensor (*f)(const torch::Tensor&), const torch::Tensor& h0,
                     const torch::Tensor& weights) {
  torch::Tensor h = h0.clone().requires_grad_(true);
  (f(h) * weights).sum().backward();
  return h.grad();
}

TEST(NetProcrustes, RotationAndGradientMatchTheSvdOnesForDistinctSingularValues) {
  torch::manual_seed(3);
  const torch::Tensor h = torch::randn({64, 3, 3}, torch::kDouble);  // about half have det < 0
  const torch::Tensor w = torch::randn({64, 3, 3}, torch::kDouble);
  const torch::Tensor r = procrustes(h);
  const torch::Tensor eye = torch::eye(3, torch::kDouble).expand({64, 3, 3});
  EXPECT_LT((torch::matmul(r, r.transpose(1, 2)) - eye).abs().max().item<double>(), 1e-12);
  EXPECT_LT((torch::linalg_det(r) - 1).abs().max().item<double>(), 1e-12);
  EXPECT_LT((r - svdProcrustes(h)).abs().max().item<double>(), 1e-12);
  const torch::Tensor ours = gradOf(procrustes, h, w), theirs = gradOf(svdProcrustes, h, w);
  EXPECT_LT((ours - theirs).abs().max().item<double>(), 1e-8 * theirs.abs().max().item<double>());
  // And against central differences of the loss, entry by entry, for the first matrices.
  for (int b = 0; b < 4; ++b) {
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) {
        torch::Tensor hp = h.index({Slice(b, b + 1)}).clone(), hm = hp.clone();
        hp[0][i][j] += 1e-6;
        hm[0][i][j] -= 1e-6;
        const double fd =
            ((procrustes(hp) - procrustes(hm)) * w.index({Slice(b, b + 1)})).sum().item<double>() /
            2e-6;
        EXPECT_NEAR(ours[b][i][j].item<double>(), fd, 1e-6 * (1 + std::abs(fd)))
            << b << " " << i << j;
      }
    }
  }
}

TEST(NetProcrustes, GradientIsFiniteForRepeatedAndZeroSingularValues) {
  const torch::Tensor eye = torch::eye(3, torch::kDouble);
  const torch::Tensor rank1 = torch::tensor({1.0, 2.0, 3.0}, torch::kDouble).view({3, 1}) *
                              torch::tensor({0.5, -1.0, 2.0}, torch::kDouble).view({1, 3});
  const torch::Tensor h =
      torch::stack({eye, 2 * eye, torch::diag(torch::tensor({1.0, 1.0, 0.0}, torch::kDouble)),
                    rank1, torch::zeros({3, 3}, torch::kDouble)});
  const torch::Tensor w = torch::randn({5, 3, 3}, torch::kDouble);
  EXPECT_TRUE(torch::isfinite(gradOf(procrustes, h, w)).all().item<bool>());
  EXPECT_FALSE(torch::isfinite(gradOf(svdProcrustes, h, w)).all().item<bool>())
      << "torch's SVD backward is expected to fail here (the reason for the custom backward)";
  // For H = c I the rotation is I and the gradient is the skew part of W divided by 2c.
  const torch::Tensor g = gradOf(procrustes, (2 * eye).unsqueeze(0), w.index({Slice(0, 1)}))[0];
  const torch::Tensor skew = (w[0] - w[0].transpose(0, 1)) / 2;
  EXPECT_LT((g - skew.transpose(0, 1) / 2).abs().max().item<double>(), 1e-9) << g << skew;
}

}  // namespace
}  // namespace hmr::net

// The person verifier's point network: trained with libtorch (hmr/net/person_net.h), run in
// Eigen by the verifier (hmr/scene/verify.h). A forward pass that disagreed with the trained one
// would score the held-out toy candidates no better than chance.
#include "hmr/net/person_net.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <random>

#include "hmr/core/error.h"
#include "hmr/scene/verify.h"
#include "test_util.h"

namespace hmr {
namespace {

// Toy candidates: a person is a narrow column 1.5-1.9 m tall with a narrower top, the others
// are as tall but wide at the top (a tree) or low and wide (a bush).
std::vector<PersonNetSample> toy(int n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(0, 1);
  std::vector<PersonNetSample> out;
  for (int i = 0; i < n; ++i) {
    PersonNetSample s;
    const int kind = i % 3;
    s.label = kind == 0 ? 1 : 0;
    const float height = kind == 2 ? 0.6f + 0.5f * u(rng) : 1.5f + 0.4f * u(rng);
    s.points.resize(32, 3);
    for (int k = 0; k < 32; ++k) {
      const float z = height * u(rng);
      const float width = kind == 0   ? (z > 0.85f * height ? 0.1f : 0.25f)
                          : kind == 1 ? 0.15f + 0.5f * z / height
                                      : 0.6f;
      s.points.row(k) << width * (u(rng) - 0.5f), width * (u(rng) - 0.5f), z;
    }
    s.features.assign(23, 0.0f);  // the verifier below normalises zero features to zero
    out.push_back(std::move(s));
  }
  return out;
}

TEST(PersonNet, TrainedInTorchScoresHeldOutCandidatesInEigen) {
  PersonNetOptions o;
  o.point_widths = {16, 32};
  o.head_widths = {16};
  o.epochs = 25;
  o.batch = 32;
  o.lr = 3e-3;
  o.threads = 1;
  const auto train = toy(600, 1), val = toy(150, 2), test = toy(300, 3);
  const PersonNetResult r = trainPersonNet(train, val, o);
  EXPECT_LT(r.train_loss, 0.3);
  EXPECT_LE(r.val_loss_after, r.val_loss_before + 1e-9) << "temperature scaling never hurts";
  EXPECT_GT(r.temperature, 0.05);
  PersonVerifier v;
  v.setPointNet(nlohmann::json::parse(r.point_net), "toy");
  ASSERT_EQ(v.netPoints(), 32);
  int right = 0;
  const VerifierFeatures f{};  // a default verifier's mean 0 and scale 1 keep them 0
  for (const PersonNetSample& s : test) right += (v.score(f, s.points) >= 0.5) == (s.label == 1);
  std::printf("  held-out toy candidates right: %d of %zu (T = %.3f)\n", right, test.size(),
              r.temperature);
  EXPECT_GE(right, 270) << "of 300";
  // Deterministic for a seed and thread count.
  EXPECT_EQ(trainPersonNet(train, val, o).point_net, r.point_net);
  // Bad samples.
  std::vector<PersonNetSample> persons_only;
  for (const auto& s : train)
    if (s.label == 1) persons_only.push_back(s);
  HMR_EXPECT_THROW_WITH(trainPersonNet(persons_only, val, o), InputError,
                        "needs persons and non-persons in its train split");
  o.epochs = 0;
  HMR_EXPECT_THROW_WITH(trainPersonNet(train, val, o), InputError, "epochs must lie in");
}

}  // namespace
}  // namespace hmr

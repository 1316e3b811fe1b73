#include "hmr/body/body_params.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "hmr/core/error.h"
#include "test_util.h"

namespace hmr {
namespace {

TEST(BodyParams, JsonRoundTrip) {
  BodyParams p;
  p.pose.setRandom();
  p.betas = Eigen::VectorXd::LinSpaced(10, -1, 1);
  p.transl << 1, 2, 3;
  const BodyParams q = bodyParamsFromJson(bodyParamsToJson(p), "t");
  EXPECT_TRUE(q.pose.isApprox(p.pose));
  EXPECT_TRUE(q.betas.isApprox(p.betas));
  EXPECT_TRUE(q.transl.isApprox(p.transl));
}

TEST(BodyParams, AcceptsNestedBatchArraysAndPartialKeys) {
  const nlohmann::json j = {{"body_pose", {std::vector<double>(69, 0.1)}},
                            {"betas", {{0.5, -0.5}}}};
  const BodyParams p = bodyParamsFromJson(j, "t");
  EXPECT_DOUBLE_EQ(p.pose(23, 2), 0.1);
  EXPECT_DOUBLE_EQ(p.pose(0, 0), 0.0);
  EXPECT_EQ(p.betas.size(), 2);
}

TEST(BodyParams, ReadsSmplxBodyAndSmplStyleKeys) {
  // SMPL-X's 63-value body pose (no hands), and LiDARHuman26M's pose/trans/beta keys.
  const BodyParams x = bodyParamsFromJson({{"body_pose", std::vector<double>(63, 0.2)}}, "t");
  EXPECT_DOUBLE_EQ(x.pose(21, 2), 0.2);
  EXPECT_DOUBLE_EQ(x.pose(22, 0), 0.0);
  std::vector<double> pose(72, 0.0);
  pose[0] = 1.5;
  pose[71] = -0.3;
  const BodyParams s =
      bodyParamsFromJson({{"pose", pose}, {"trans", {1, 2, 3}}, {"beta", {0.5}}}, "t");
  EXPECT_DOUBLE_EQ(s.pose(0, 0), 1.5);
  EXPECT_DOUBLE_EQ(s.pose(23, 2), -0.3);
  EXPECT_DOUBLE_EQ(s.transl.z(), 3);
  EXPECT_DOUBLE_EQ(s.betas[0], 0.5);
}

TEST(BodyParams, BadInputNamesFileAndKey) {
  HMR_EXPECT_THROW_WITH(bodyParamsFromJson({{"body_pose", std::vector<double>(60, 0.0)}}, "p.json"),
                        InputError, "p.json: key 'body_pose' has 60 values, expected 69");
  HMR_EXPECT_THROW_WITH(bodyParamsFromJson({{"transl", {1, "x", 3}}}, "p.json"), InputError,
                        "key 'transl' must hold numbers");
  HMR_EXPECT_THROW_WITH(bodyParamsFromJson(nlohmann::json::array(), "p.json"), InputError,
                        "expected a JSON object");
  HMR_EXPECT_THROW_WITH(bodyParamsFromJson({{"pose", 1}}, "p.json"), InputError,
                        "key 'pose' has 1 values, expected 72");
  HMR_EXPECT_THROW_WITH(bodyParamsFromJson({{"name", 1}}, "p.json"), InputError,
                        "none of the keys");
  test::TempDir dir;
  test::writeText(dir / "bad.json", "{\"global_orient\": [0, 0,");
  HMR_EXPECT_THROW_WITH(readBodyParams(dir / "bad.json"), InputError, "bad.json: invalid JSON");
}

}  // namespace
}  // namespace hmr

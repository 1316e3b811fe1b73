// Runs the real `hmr` executable: `hmr body`, `hmr build-model` and the messages for bad input.
#include "cli_support.h"

namespace hmr {
namespace {

TEST(Cli, BodyWritesTheRestPoseOfOpenBody) {
  test::TempDir dir;
  const CliRun r = runHmr("body --out " + (dir / "rest.obj").string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("6889 vertices"), std::string::npos) << r.output;
  const TriangleMesh m = readMesh(dir / "rest.obj");
  EXPECT_EQ(m.vertices.rows(), 6889);
  EXPECT_NEAR(m.vertices.col(1).maxCoeff() - m.vertices.col(1).minCoeff(), 1.70, 0.05);
}

TEST(Cli, BodyTakesPoseFilesBetasAndLevels) {
  test::TempDir dir;
  CliRun r = runHmr("body --pose " + kData + "/sit_pose.json --betas 2,0,0 --out " +
                    (dir / "sit.ply").string());
  ASSERT_EQ(r.status, 0) << r.output;
  const TriangleMesh sit = readMesh(dir / "sit.ply");
  // Sitting: the knees are well ahead of the pelvis.
  EXPECT_GT(sit.vertices.col(2).maxCoeff(), 0.4);
  r = runHmr("body --level 9 --out " + (dir / "coarse.obj").string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(readMesh(dir / "coarse.obj").vertices.rows(), 24);
}

TEST(Cli, BadInputGivesClearMessages) {
  test::TempDir dir;
  CliRun r = runHmr("body --pose " + kData + "/bad_pose.json --out " + (dir / "x.obj").string());
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("bad_pose.json: key 'body_pose' has 5 values, expected 69"),
            std::string::npos)
      << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "x.obj"));
  r = runHmr("body --betas 1,2,3,4,5,6,7,8,9,10,11 --out " + (dir / "x.obj").string());
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("11 values given, the model has 10"), std::string::npos) << r.output;
  r = runHmr("body --out " + (dir / "x.stl").string());
  EXPECT_NE(r.output.find("unknown mesh format"), std::string::npos) << r.output;
  r = runHmr("body --model /nonexistent.npz --out " + (dir / "x.obj").string());
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("/nonexistent.npz"), std::string::npos) << r.output;
  test::writeText(dir / "broken.npz", "not a zip");
  r = runHmr("body --model " + (dir / "broken.npz").string() + " --out " +
             (dir / "x.obj").string());
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("broken.npz: not a readable .npz"), std::string::npos) << r.output;
  r = runHmr("build-model --assets /nonexistent/mh --out " + (dir / "m.npz").string());
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("MakeHuman asset folder '/nonexistent/mh' does not exist"),
            std::string::npos)
      << r.output;
  r = runHmr("frobnicate");
  EXPECT_NE(r.status, 0);
}

// The shipped OpenBody model (resources/openbody.npz) is what `hmr build-model` makes from the
// MakeHuman assets (to 1e-5: see expectNpzClose).
TEST(Cli, BuildModelReproducesTheShippedModel) {
  HMR_SKIP_WITHOUT_SHARED_ASSETS();
  const std::filesystem::path assets = test::sharedAssetsDir();
  test::TempDir dir;
  const CliRun r = runHmr("build-model --quiet --assets " + assets.string() + " --out " +
                          (dir / "m.npz").string());
  ASSERT_EQ(r.status, 0) << r.output;
  expectNpzClose(dir / "m.npz", std::filesystem::path(HMR_TEST_RESOURCES) / "openbody.npz", 1e-5,
                 "resources/openbody.npz is stale: rerun `hmr build-model --assets "
                 "../shared/makehuman --out resources/openbody.npz`");
}

}  // namespace
}  // namespace hmr

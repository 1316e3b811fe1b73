// Runs the real `hmr` executable: `hmr demo`: every file it writes and the scene demo's figures.
#include "cli_support.h"

namespace hmr {
namespace {

// Every file the README names for the demo, and the figures of its examples (the body model's
// heights and poses, the crop fit, MeshIK), with or without the shared motion clips (the crop
// is a clip's frame with them, a procedural pose without; both measured: crop MPVPE 2.4 / 3.0 cm,
// MeshIK 0.71 / 0.67 cm and MPERE 0.035 / 0.032).
TEST(Cli, DemoWritesEveryFileTheReadmeNamesAndItsExampleFigures) {
  test::TempDir dir;
  const CliRun r = runHmr("demo --out " + (dir / "demo").string());
  ASSERT_EQ(r.status, 0) << r.output;
  const std::filesystem::path out = dir / "demo";
  std::vector<std::string> files = {"rest.obj", "crop_points.ply", "crop_fit.obj",
                                    "crop_truth.obj"};
  for (const char* pose : {"walk", "sit", "phone"}) {
    files.push_back(std::string(pose) + ".obj");
    files.push_back(std::string(pose) + ".json");
  }
  for (const char* shape : {"beta0_minus2", "beta0_plus2", "beta1_minus2", "beta1_plus2"})
    files.push_back(std::string(shape) + ".obj");
  for (int l = 0; l < 10; ++l) files.push_back(fmt::format("level{}.obj", l));
  for (int f = 0; f < 3; ++f) {
    files.push_back(fmt::format("scene/frame_{:06d}.pcd", f));
    files.push_back(fmt::format("scene/frame_{:06d}.gt.json", f));
    files.push_back(fmt::format("results/frame_{:06d}.json", f));
  }
  for (const std::string& f : files) EXPECT_TRUE(std::filesystem::is_regular_file(out / f)) << f;
  // Up to four people of frame 0, each with its points, its fit and its truth.
  int people = 0;
  for (int k = 0; k < 4; ++k) {
    const std::string stem = fmt::format("scene_person{}_", k);
    if (!std::filesystem::exists(out / (stem + "points.ply"))) continue;
    ++people;
    EXPECT_EQ(readMesh(out / (stem + "fit.obj")).vertices.rows(), 6889) << stem;
    EXPECT_EQ(readMesh(out / (stem + "truth.obj")).vertices.rows(), 6889) << stem;
  }
  EXPECT_GE(people, 1);
  EXPECT_NE(r.output.find("hierarchy vertex counts: 6889 3624 1910 1014 544 291 155 83 45 24"),
            std::string::npos)
      << r.output;
  for (const char* line :
       {"rest.obj            height 1.699 m", "beta0_minus2.obj    height 1.509 m",
        "beta0_plus2.obj     height 1.890 m",
        "walk.obj            MPERE vs rest 0.0203, MPJPE vs rest 21.2 cm"})
    EXPECT_NE(r.output.find(line), std::string::npos) << line << "\n" << r.output;
  double fit_mpvpe = 0, fit_mpere = 0, ik_mpvpe = 0, ik_mpere = 0;
  const auto fit_at = r.output.find("(2 cm noise): MPVPE");
  const auto ik_at = r.output.find("with 1 cm noise: MPVPE");
  ASSERT_NE(fit_at, std::string::npos) << r.output;
  ASSERT_NE(ik_at, std::string::npos) << r.output;
  ASSERT_EQ(std::sscanf(r.output.c_str() + fit_at, "(2 cm noise): MPVPE %lf cm, MPERE %lf",
                        &fit_mpvpe, &fit_mpere),
            2);
  ASSERT_EQ(std::sscanf(r.output.c_str() + ik_at, "with 1 cm noise: MPVPE %lf cm, MPERE %lf",
                        &ik_mpvpe, &ik_mpere),
            2);
  EXPECT_LT(fit_mpvpe, 3.5);
  EXPECT_LT(ik_mpvpe, 0.8);
  EXPECT_LT(ik_mpere, 0.04);
}

TEST(Cli, DemoRunsTheSceneDemo) {
  HMR_SKIP_WITHOUT_SHARED_MOTIONS();
  test::TempDir dir;
  const CliRun r = runHmr("demo --out " + (dir / "demo").string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("(hmr-scene): 3 frames, 3 in this shard: 3 processed"), std::string::npos)
      << r.output;
  // The figures, not just the word: on the street scene (trees, posts, bicycles, ... occlude
  // people: 15 of the 24 have 50 points or more) every eligible person is found, no false
  // person (a cut tree trunk the verifier scores 0.7 stays below 0.75), and the body errors
  // stay near what is measured (a 3 cm margin for noise). With the learned engine (the default
  // where it is built: lidar-hmr with the shipped weights): MPJPE 7.6, PA-MPJPE 5.4, MPVPE 8.3 cm.
  // With Smplify-Cloud alone (builds without it, e.g. the sanitizer's): 20.8, 11.6, 21.9 cm.
  double mpjpe = 0, pa = 0, mpvpe = 0;
  const auto at = r.output.find("bodies     MPJPE");
  ASSERT_NE(at, std::string::npos) << r.output;
  ASSERT_EQ(
      std::sscanf(r.output.c_str() + at, "bodies     MPJPE %lf cm, PA-MPJPE %lf cm, MPVPE %lf cm",
                  &mpjpe, &pa, &mpvpe),
      3)
      << r.output.substr(at, 80);
#ifdef HMR_HAVE_NET
  const std::string engine = "lidar-hmr";
  const double bound[3] = {10.6, 8.4, 11.2};
#else
  const std::string engine = "smplify-cloud";
  const double bound[3] = {23.8, 14.6, 24.9};
#endif
  EXPECT_NE(r.output.find("engine: " + engine), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("all        recall 100.0%  (15 of 15); false positives 0.00 per frame"),
            std::string::npos)
      << r.output;
  EXPECT_LT(mpjpe, bound[0]);
  EXPECT_LT(pa, bound[1]);
  EXPECT_LT(mpvpe, bound[2]);
  EXPECT_TRUE(std::filesystem::exists(dir / "demo/results/frame_000002.json"));
  EXPECT_EQ(readMesh(dir / "demo/scene_person0_fit.obj").vertices.rows(), 6889);
  EXPECT_EQ(readMesh(dir / "demo/scene_person3_truth.obj").vertices.rows(), 6889);
  EXPECT_GT(readMesh(dir / "demo/scene_person0_points.ply").vertices.rows(), 50);
}

}  // namespace
}  // namespace hmr

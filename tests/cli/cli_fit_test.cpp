// Runs the real `hmr` executable: `hmr fit` and `hmr train-pose-prior`.
#include "cli_support.h"

namespace hmr {
namespace {

// The studio's correction refit and `hmr fit --init` are one function with one set of defaults:
// a person corrected in the document, exported as the studio exports it, refitted by the
// command line from those files, gives the same body to 1e-6 m.
TEST(Cli, FitInitReproducesTheStudiosRefit) {
  test::TempDir dir;
  auto model = std::make_shared<const BodyModel>(loadBodyModel(HMR_TEST_MODEL));
  auto prior = std::make_shared<const PosePrior>(
      PosePrior::load(std::string(HMR_SOURCE_RESOURCES) + "/pose_prior.npz"));
  const PoseSampler sampler(nullptr, model->numBetas());
  PersonSynthOptions po;
  po.occluder_probability = 0;
  const PersonSample s = synthesizePerson(*model, sampler, builtinSensor("hdl64e"), po, 61);
  studio::StudioPerson p;
  p.result.id = 3;
  p.result.reconstructed = true;
  std::mt19937_64 rng(61);
  p.result.params = s.params;
  for (int q = 3; q < 72; ++q) p.result.params.pose.data()[q] += gaussian(rng, 0.08);
  p.reference = p.result.params;
  p.result.crop.points = s.points;
  for (const char* name : {"left_wrist", "right_ankle"}) {  // two corrections, one far
    const int k = *smplJointIndex(name);
    p.user_set[static_cast<std::size_t>(k)] = true;
    p.keypoints.row(k) = s.joints.row(k);
  }
  const studio::Document doc(model, prior, {});
  p.result = doc.refit(p, RefitMode::kFinal);  // what the studio shows after the correction
  studio::exportPerson(dir.path(), "f", p, *model);
  const CliRun r =
      runHmr("fit --init " + (dir / "f_person3_engine.json").string() + " --keypoints " +
             (dir / "f_person3_keypoints.json").string() + " --points " +
             (dir / "f_person3_points.pcd").string() + " --out " + (dir / "cli.json").string());
  ASSERT_EQ(r.status, 0) << r.output;
  const nlohmann::json cli = readJsonFile(dir / "cli.json");
  double worst = 0;
  for (int k = 0; k < kNumJoints; ++k) {
    for (int c = 0; c < 3; ++c)
      worst = std::max(
          worst, std::abs(cli["joints"][static_cast<std::size_t>(k)][static_cast<std::size_t>(c)]
                              .get<double>() -
                          p.result.joints(k, c)));
  }
  EXPECT_LT(worst, 1e-6) << "largest joint coordinate difference, m; studio "
                         << p.result.fit.points_used << " points, " << p.result.fit.iterations
                         << " iterations, " << p.result.fit.message << "; cli "
                         << cli["summary"].dump();
}

TEST(Cli, FitRecoversASyntheticPerson) {
  test::TempDir dir;
  CliRun r =
      runHmr("synth persons --count 3 --distance 8:12 --occluders 0 --seed 21 --quiet --out " +
             (dir / "data").string());
  ASSERT_EQ(r.status, 0) << r.output;
  const PersonDataset data = PersonDataset::open(dir / "data");
  const PersonSample s = data.get("train", 0);
  writeCropPly(s, dir / "crop.ply");
  nlohmann::json joints = nlohmann::json::array();
  for (int k = 0; k < 24; ++k)
    joints.push_back({s.joints(k, 0) + 0.01, s.joints(k, 1) - 0.01, s.joints(k, 2)});
  writeJsonFile(dir / "kp.json", {{"joints", joints}});
  r = runHmr("fit --points " + (dir / "crop.ply").string() + " --keypoints " +
             (dir / "kp.json").string() + " --out " + (dir / "fit.json").string() + " --mesh " +
             (dir / "fit.obj").string());
  ASSERT_EQ(r.status, 0) << r.output;
  const nlohmann::json fit = readJsonFile(dir / "fit.json");
  EXPECT_EQ(fit["body_pose"].size(), 69u);
  EXPECT_TRUE(fit["summary"].contains("termination"));
  double err = 0;
  for (int k = 0; k < 24; ++k) {
    err += (Eigen::Vector3d(fit["joints"][k][0], fit["joints"][k][1], fit["joints"][k][2]) -
            s.joints.row(k).transpose())
               .norm() /
           24;
  }
  EXPECT_LT(err, 0.03);
  EXPECT_EQ(readMesh(dir / "fit.obj").vertices.rows(), 6889);
  // Refit from the result (the studio's edit-then-refit).
  r = runHmr("fit --points " + (dir / "crop.ply").string() + " --keypoints " +
             (dir / "kp.json").string() + " --init " + (dir / "fit.json").string() + " --out " +
             (dir / "refit.json").string());
  EXPECT_EQ(r.status, 0) << r.output;
  // The crop is read by its content, not its name: the same PLY as crop.dat fits the same.
  std::filesystem::copy_file(dir / "crop.ply", dir / "crop.dat");
  r = runHmr("fit --points " + (dir / "crop.dat").string() + " --keypoints " +
             (dir / "kp.json").string() + " --out " + (dir / "dat.json").string());
  ASSERT_EQ(r.status, 0) << r.output;
  const nlohmann::json dat = readJsonFile(dir / "dat.json");
  EXPECT_EQ(dat["summary"]["points_used"], fit["summary"]["points_used"]);
  for (int k = 0; k < 24; ++k) {
    for (int c = 0; c < 3; ++c)
      EXPECT_NEAR(dat["joints"][k][c].get<double>(), fit["joints"][k][c].get<double>(), 1e-3);
  }
  test::writeText(dir / "crop.txt", "not a point cloud\n");
  r = runHmr("fit --points " + (dir / "crop.txt").string() + " --out " + (dir / "x.json").string());
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("crop.txt: no reader recognises this file"), std::string::npos)
      << r.output;
  // Bad input.
  writeJsonFile(dir / "kp15.json",
                {{"joints", std::vector<std::vector<double>>(15, {0.0, 0.0, 0.0})}});
  r = runHmr("fit --keypoints " + (dir / "kp15.json").string() + " --out " +
             (dir / "x.json").string());
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("\"joints\" has 15 entries, expected 24"), std::string::npos) << r.output;
  writeMesh(dir / "empty.ply", Points3(0, 3), Faces3(0, 3));
  r = runHmr("fit --points " + (dir / "empty.ply").string() + " --out " +
             (dir / "x.json").string());
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("empty.ply: the point crop is empty"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "x.json"));
}

TEST(Cli, FitOptionsTakeEffect) {
  test::TempDir dir;
  CliRun r =
      runHmr("synth persons --count 2 --distance 8:12 --occluders 0 --seed 22 --quiet --out " +
             (dir / "data").string());
  ASSERT_EQ(r.status, 0) << r.output;
  const PersonSample s = PersonDataset::open(dir / "data").get("train", 0);
  writeCropPly(s, dir / "crop.ply");
  nlohmann::json joints = nlohmann::json::array();
  for (int k = 0; k < 24; ++k)
    joints.push_back({s.joints(k, 0) + 0.02, s.joints(k, 1) - 0.01, s.joints(k, 2) + 0.01});
  writeJsonFile(dir / "kp.json", {{"joints", joints}});
  const std::string base = "fit --points " + (dir / "crop.ply").string() + " --keypoints " +
                           (dir / "kp.json").string() + " --out ";
  const auto fitWith = [&](const std::string& name, const std::string& extra) {
    const CliRun run = runHmr(base + (dir / name).string() + extra);
    EXPECT_EQ(run.status, 0) << run.output;
    return readJsonFile(dir / name);
  };
  const nlohmann::json plain = fitWith("plain.json", "");
  const nlohmann::json no_prior = fitWith("no_prior.json", " --no-prior");
  const nlohmann::json sigma = fitWith("sigma.json", " --keypoint-sigma 0.2");
  const nlohmann::json point_sigma = fitWith("point_sigma.json", " --point-sigma 0.2");
  EXPECT_NE(plain["body_pose"], no_prior["body_pose"]);
  EXPECT_NE(plain["summary"]["final_cost"], sigma["summary"]["final_cost"]);
  EXPECT_NE(plain["summary"]["final_cost"], point_sigma["summary"]["final_cost"]);
  const nlohmann::json moved = fitWith("moved.json", " --prior " + movedPosePrior(dir).string());
  EXPECT_NE(plain["body_pose"], moved["body_pose"]) << "--prior ignored";
  // --init: a refit from the fitted body starts at (nearly) the converged cost.
  const nlohmann::json refit = fitWith("refit.json", " --init " + (dir / "plain.json").string());
  EXPECT_LT(refit["summary"]["initial_cost"].get<double>(),
            0.5 * plain["summary"]["initial_cost"].get<double>());
  // Points only: the cold start tries --heading-starts headings.
  const CliRun one = runHmr("fit --points " + (dir / "crop.ply").string() +
                            " --heading-starts 1 --out " + (dir / "h1.json").string());
  const CliRun four = runHmr("fit --points " + (dir / "crop.ply").string() +
                             " --heading-starts 4 --out " + (dir / "h4.json").string());
  ASSERT_EQ(one.status, 0) << one.output;
  ASSERT_EQ(four.status, 0) << four.output;
  EXPECT_LE(readJsonFile(dir / "h4.json")["summary"]["final_cost"].get<double>(),
            readJsonFile(dir / "h1.json")["summary"]["final_cost"].get<double>());
}

// --components and --seed of train-pose-prior take effect: the mixture has that many
// components, and another seed gives another prior.
TEST(Cli, TrainPosePriorComponentsAndSeedTakeEffect) {
  HMR_SKIP_WITHOUT_SHARED_MOTIONS();
  test::TempDir dir;
  CliRun r = runHmr("train-pose-prior --components 3 --seed 5 --out " + (dir / "a.npz").string());
  ASSERT_EQ(r.status, 0) << r.output;
  r = runHmr("train-pose-prior --components 3 --seed 6 --out " + (dir / "b.npz").string());
  ASSERT_EQ(r.status, 0) << r.output;
  const NpzArchive a = readNpz(dir / "a.npz"), b = readNpz(dir / "b.npz");
  EXPECT_EQ(a.at("weights").shape, std::vector<std::size_t>{3});
  EXPECT_EQ(a.at("means").shape, (std::vector<std::size_t>{3, 69}));
  EXPECT_NE(a.at("means").values<double>(), b.at("means").values<double>()) << "--seed ignored";
  r = runHmr("train-pose-prior --components 0 --out " + (dir / "c.npz").string());
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("too few for 0 components"), std::string::npos) << r.output;
}

TEST(Cli, TrainPosePriorReproducesTheShippedPrior) {
  HMR_SKIP_WITHOUT_SHARED_MOTIONS();
  test::TempDir dir;
  const CliRun r = runHmr("train-pose-prior --out " + (dir / "prior.npz").string());
  ASSERT_EQ(r.status, 0) << r.output;
  expectNpzClose(
      dir / "prior.npz", std::string(HMR_SOURCE_RESOURCES) + "/pose_prior.npz", 1e-9,
      "resources/pose_prior.npz is not what `hmr train-pose-prior` makes now: regenerate it");
}

}  // namespace
}  // namespace hmr

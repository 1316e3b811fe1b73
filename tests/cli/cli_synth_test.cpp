// Runs the real `hmr` executable: `hmr synth`, `hmr train-verifier` and `hmr eval-verifier`.
#include "cli_support.h"

namespace hmr {
namespace {

// --clutter chooses what stands beside the people.
TEST(Cli, SceneClutter) {
  test::TempDir dir;
  std::map<std::string, std::uintmax_t> bytes;
  for (const char* clutter : {"none", "boxes", "street"}) {
    const auto out = dir / clutter;
    const CliRun r =
        runHmr(std::string("synth scene --persons 2 --frames 1 --seed 5 --quiet --clutter ") +
               clutter + " --out " + out.string());
    ASSERT_EQ(r.status, 0) << r.output;
    EXPECT_EQ(readJsonFile(out / "scene.json").at("clutter"), clutter);
    bytes[clutter] = std::filesystem::file_size(out / "frame_000000.pcd");
  }
  // More objects, more returns (the people are the same: they are placed first).
  EXPECT_LT(bytes["none"], bytes["boxes"]);
  EXPECT_LT(bytes["none"], bytes["street"]);
  EXPECT_EQ(readJsonFile(dir / "none/frame_000000.gt.json").at("persons").dump(),
            readJsonFile(dir / "street/frame_000000.gt.json").at("persons").dump());
  CliRun r = runHmr("synth scene --clutter forest --quiet --out " + (dir / "x").string());
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("--clutter: forest not in {none,boxes,street}"), std::string::npos)
      << r.output;
}

#ifdef HMR_HAVE_NET
// train-verifier writes a verifier (its point network is trained in hmr-net, so builds without the
// learned engine leave this out) that hmr run takes with --verifier; none turns verification off.
TEST(Cli, TrainVerifierAndRunWithIt) {
  test::TempDir dir;
  CliRun r = runHmr("synth scene --persons 2 --frames 1 --seed 5 --quiet --clutter street --out " +
                    (dir / "street").string());
  ASSERT_EQ(r.status, 0) << r.output;
  const auto v = dir / "v.json";
  r = runHmr("train-verifier --scenes 3 --frames 1 --persons 4 --quiet --out " + v.string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("val: "), std::string::npos) << r.output;
  const nlohmann::json trained = readJsonFile(v);
  EXPECT_EQ(trained.at("format"), "hmr-person-verifier");
  EXPECT_EQ(trained.at("trained_on").at("scenes"), 3);
  EXPECT_EQ(trained.at("version"), 2) << "the point network (hmr-net trains it)";
  EXPECT_TRUE(trained.contains("point_net"));
  EXPECT_NE(r.output.find("expected calibration error"), std::string::npos) << r.output;
  r = runHmr("eval-verifier --scenes 2 --frames 1 --persons 4 --quiet --verifier " + v.string() +
             " --json " + (dir / "eval.json").string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("its logistic classifier alone"), std::string::npos) << r.output;
  const nlohmann::json eval = readJsonFile(dir / "eval.json");
  EXPECT_GE(eval.at("point_net").at("ece").get<double>(), 0.0);
  EXPECT_EQ(eval.at("sensors"), "waymo64") << "the sensor training leaves out";
  const std::string run =
      "run " + (dir / "street").string() + " --engine smplify-cloud --heading-starts 1 --quiet";
  r = runHmr(run + " --verifier " + v.string() + " --out " + (dir / "r1").string());
  ASSERT_EQ(r.status, 0) << r.output;
  const nlohmann::json verified = readJsonFile(dir / "r1/frame_000000.json");
  for (const auto& p : verified.at("persons")) {
    EXPECT_GE(p.at("verifier_score").get<double>(), 0.5) << "below the threshold: dropped";
    EXPECT_GE(p.at("person_score").get<double>(), 0.5);
  }
  r = runHmr(run + " --verifier none --min-person-score 0 --out " + (dir / "r2").string());
  ASSERT_EQ(r.status, 0) << r.output;
  const nlohmann::json all = readJsonFile(dir / "r2/frame_000000.json").at("persons");
  ASSERT_FALSE(all.empty());
  for (const auto& p : all) EXPECT_EQ(p.at("verifier_score"), -1) << "not verified";
  EXPECT_GT(all.size(), readJsonFile(dir / "r1/frame_000000.json").at("persons").size())
      << "street clutter is found without the verifier and dropped with it";
  r = runHmr(run + " --verifier " + (dir / "missing.json").string() + " --out " +
             (dir / "r3").string());
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("missing.json"), std::string::npos) << r.output;
  r = runHmr("train-verifier --scenes 1 --quiet --out " + v.string());
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("--scenes: at least 2"), std::string::npos) << r.output;
}
#endif

// `hmr synth export` writes the sample that --split and --index name: its points, and the mesh
// of its parameters.
TEST(Cli, SynthExportWritesTheNamedSample) {
  test::TempDir dir;
  CliRun r = runHmr("synth persons --count 6 --seed 2 --val-fraction 0.5 --quiet --out " +
                    (dir / "ds").string());
  ASSERT_EQ(r.status, 0) << r.output;
  const PersonDataset data = PersonDataset::open(dir / "ds");
  ASSERT_GE(data.size("val"), 2u);
  r = runHmr("synth export --dataset " + (dir / "ds").string() + " --split val --index 1 --out " +
             (dir / "ex").string());
  ASSERT_EQ(r.status, 0) << r.output;
  const PersonSample s = data.get("val", 1);
  ASSERT_NE(s.points, data.get("val", 0).points);
  // Both are in the sensor frame turned about z so that the crop centre lies on +x.
  const Eigen::Matrix3d turn =
      Eigen::AngleAxisd(-std::atan2(s.centre.y(), s.centre.x()), Eigen::Vector3d::UnitZ())
          .toRotationMatrix();
  const TriangleMesh points = readMesh(dir / "ex_points.ply");
  ASSERT_EQ(points.vertices.rows(), static_cast<Eigen::Index>(s.points.size()));
  for (std::size_t i = 0; i < s.points.size(); ++i)
    EXPECT_LT((points.vertices.row(static_cast<Eigen::Index>(i)).transpose() -
               turn * s.points[i].cast<double>())
                  .norm(),
              1e-4)
        << "point " << i;
  const TriangleMesh mesh = readMesh(dir / "ex_mesh.obj");
  EXPECT_GT(mesh.faces.rows(), 0);
  const Points3 truth = loadBodyModel(HMR_TEST_MODEL).forward(s.params).vertices * turn.transpose();
  ASSERT_EQ(mesh.vertices.rows(), truth.rows());
  EXPECT_LT((mesh.vertices - truth).cwiseAbs().maxCoeff(), 1e-4);  // OBJ's printed digits
}

}  // namespace
}  // namespace hmr

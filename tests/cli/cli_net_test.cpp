// Runs the real `hmr` executable: The learned engine's commands: `hmr train`, `hmr infer`, `hmr
// eval`.
#include "cli_support.h"

#ifdef HMR_HAVE_NET
namespace hmr {
namespace {

// hmr train (2 steps of a tiny network), then hmr infer and hmr eval on its weights: the output
// keys, the table's rows and bins, and the messages for bad input.
TEST(Cli, TrainInferEvalOnATinyNetwork) {
  test::TempDir dir;
  {
    std::ofstream(dir / "tiny.json") << R"({"net": {"num_points": 128, "point_tokens": 16,
      "channels": [16, 24], "grid_m": [0.15], "neighbours": 8, "token_dim": 32},
      "prn_steps": 1, "e2e_steps": 1, "prn_batch": 2, "e2e_batch": 2, "val_steps": 10,
      "val_samples": 2, "log_steps": 1, "checkpoint_steps": 10})";
  }
  CliRun r = runHmr("train --config " + (dir / "tiny.json").string() + " --out " +
                    (dir / "run").string() + " --quiet");
  ASSERT_EQ(r.status, 0) << r.output;
  ASSERT_TRUE(std::filesystem::exists(dir / "run" / "weights.pt")) << r.output;
  const std::string weights = " --weights " + (dir / "run" / "weights.pt").string();
  r = runHmr("synth persons --count 12 --seed 9 --out " + (dir / "data").string() + " --quiet");
  ASSERT_EQ(r.status, 0) << r.output;
  writeCropPly(PersonDataset::open(dir / "data").get("train", 0), dir / "crop.ply");

  r = runHmr("infer --points " + (dir / "crop.ply").string() + " --out " +
             (dir / "infer.json").string() + " --mesh " + (dir / "infer.obj").string() + weights);
  ASSERT_EQ(r.status, 0) << r.output;
  const nlohmann::json inf = readJsonFile(dir / "infer.json");
  for (const char* k :
       {"global_orient", "body_pose", "betas", "transl", "joints", "prn_joints", "timings_ms"})
    EXPECT_TRUE(inf.contains(k)) << k;
  EXPECT_EQ(inf.at("prn_joints").size(), 15U);
  EXPECT_EQ(readMesh(dir / "infer.obj").vertices.rows(),
            loadBodyModel(HMR_TEST_MODEL).numVertices());

  r = runHmr("eval --data " + (dir / "data").string() +
             " --split train --count 2 --no-smplify --decompose --quiet --json " +
             (dir / "eval.json").string() + weights);
  ASSERT_EQ(r.status, 0) << r.output;
  const nlohmann::json ev = readJsonFile(dir / "eval.json");
  for (const char* row : {"PRN", "PRN+MRN", "LiDAR-HMR", "LiDAR-HMR+fit"}) {
    ASSERT_TRUE(ev.at("rows").contains(row)) << row;
    EXPECT_EQ(ev["rows"][row]["all"]["persons"], 2) << row;
    for (const char* bin : {"<50", "50-100", "100-300", ">300"})
      EXPECT_TRUE(ev["rows"][row].contains(bin));
  }
  EXPECT_TRUE(ev["rows"]["PRN"]["all"]["mpvpe_cm"].is_null()) << "PRN gives joints only";
  EXPECT_TRUE(ev["rows"]["LiDAR-HMR"]["all"]["mpvpe_cm"].is_number());
  EXPECT_FALSE(ev["rows"].contains("Smplify-Cloud"));
  // --decompose: the true pose (its root joint where the truth has it) leaves only the shape's
  // error, a few cm at most, whatever the tiny network's betas.
  for (const char* row :
       {"true pose, mean shape", "true pose, LiDAR-HMR shape", "LiDAR-HMR pose, true shape"}) {
    ASSERT_TRUE(ev.at("rows").contains(row)) << row;
    EXPECT_TRUE(ev["rows"][row]["all"]["mpere"].is_number()) << row;
  }
  EXPECT_LT(ev["rows"]["true pose, mean shape"]["all"]["mpjpe_cm"].get<double>(), 6.0);

  // hmr run with the learned engines (run in hmr-net): every person says which engine made it.
  r = runHmr("synth scene --persons 2 --frames 1 --seed 4 --quiet --out " +
             (dir / "scene").string());
  ASSERT_EQ(r.status, 0) << r.output;
  for (const char* engine : {"lidar-hmr", "lidar-hmr+fit"}) {
    const auto out = dir / (std::string("run_") + engine);
    // A two-step network's bodies explain few points: keep every candidate.
    r = runHmr("run " + (dir / "scene").string() + " --out " + out.string() + " --engine " +
               engine + weights + " --min-person-score 0 --quiet");
    ASSERT_EQ(r.status, 0) << r.output;
    EXPECT_NE(r.output.find(std::string("engine: ") + engine), std::string::npos) << r.output;
    const nlohmann::json frame = readJsonFile(out / "frame_000000.json");
    ASSERT_FALSE(frame.at("persons").empty());
    for (const auto& p : frame.at("persons")) {
      if (!p.contains("joints")) continue;  // too few points
      EXPECT_EQ(p.at("engine"), engine);
      EXPECT_GE(p.at("network_confidence").get<double>(), 0.0);
      EXPECT_LE(p.at("network_confidence").get<double>(), 1.0);
    }
  }
  r = runHmr("run " + (dir / "scene").string() + " --out " + (dir / "run_sc").string() +
             " --engine smplify-cloud --quiet");
  ASSERT_EQ(r.status, 0) << r.output;
  const nlohmann::json run_sc = readJsonFile(dir / "run_sc" / "frame_000000.json");
  for (const auto& p : run_sc.at("persons")) {
    if (p.contains("joints")) {
      EXPECT_EQ(p.at("engine"), "smplify-cloud");
    }
    EXPECT_FALSE(p.contains("network_confidence"));
  }
  r = runHmr("run " + (dir / "scene").string() + " --out " + (dir / "run_x").string() +
             " --engine lidar-hmr --weights " + (dir / "missing.pt").string());
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("missing.pt"), std::string::npos) << r.output;

  // Bad input: one line naming the problem.
  r = runHmr("infer --points " + (dir / "crop.ply").string() + " --out x.json --weights " +
             (dir / "tiny.json").string());
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("tiny.json"), std::string::npos) << r.output;
  r = runHmr("eval --data " + (dir / "data").string() + " --split test" + weights);
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("--split 'test': expected train or val"), std::string::npos) << r.output;
  r = runHmr("infer --points " + (dir / "missing.ply").string() + " --out x.json" + weights);
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("missing.ply"), std::string::npos) << r.output;
}

// The shipped network alone (--engine lidar-hmr) keeps the people that the default engine
// (lidar-hmr+fit) keeps: its unfitted bodies are judged with a 15 cm tolerance. With the fitted
// bodies' 5 cm one it dropped every person (0 of 78 on the held-out sequence 401).
TEST(Cli, TheShippedNetworkAloneKeepsThePeople) {
  test::TempDir dir;
  CliRun r =
      runHmr("synth scene --persons 6 --frames 2 --seed 31 --quiet --out " + (dir / "s").string());
  ASSERT_EQ(r.status, 0) << r.output;
  const auto matched = [&](const std::string& engine) {
    const CliRun run = runHmr("run " + (dir / "s").string() + " --quiet --engine " + engine +
                              " --out " + (dir / engine).string());
    EXPECT_EQ(run.status, 0) << run.output;
    // The summary's "bodies ... over N matched persons".
    int n = -1;
    const auto end = run.output.find(" matched persons");
    const auto at = end == std::string::npos ? end : run.output.rfind("over ", end);
    if (at != std::string::npos) std::sscanf(run.output.c_str() + at, "over %d matched", &n);
    return n;
  };
  const int fitted = matched("lidar-hmr+fit"), network = matched("lidar-hmr");
  ASSERT_GT(fitted, 0);
  EXPECT_GE(network, fitted - 1) << "lidar-hmr+fit matched " << fitted;  // 10 and 10 measured
}

// No library's noise reaches the user: libtorch's "scatter_reduce() is in beta" warning, glog's
// "Logging before InitGoogleLogging()" line (Ceres), nor any other [W ...] torch warning.
TEST(Cli, NoLibraryNoiseInInferAndRun) {
  HMR_SKIP_WITHOUT_SHARED_MOTIONS();
  test::TempDir dir;
  CliRun r = runHmr("synth scene --frames 1 --persons 3 --seed 12 --out " +
                    (dir / "scene").string() + " --quiet");
  ASSERT_EQ(r.status, 0) << r.output;
  r = runHmr("synth persons --count 2 --seed 4 --out " + (dir / "data").string() + " --quiet");
  ASSERT_EQ(r.status, 0) << r.output;
  writeCropPly(PersonDataset::open(dir / "data").get("train", 0), dir / "crop.ply");
  std::string all;
  for (const std::string& args :
       {"infer --points " + (dir / "crop.ply").string() + " --out " + (dir / "i.json").string(),
        "run " + (dir / "scene").string() + " --out " + (dir / "a").string(),
        "run " + (dir / "scene").string() + " --engine lidar-hmr+fit --out " + (dir / "b").string(),
        "run " + (dir / "scene").string() + " --engine smplify-cloud --out " +
            (dir / "c").string()}) {
    r = runHmr(args);
    EXPECT_EQ(r.status, 0) << args << "\n" << r.output;
    all += r.output;
  }
  for (const char* noise :
       {"scatter_reduce", "is in beta", "InitGoogleLogging", "[W ", "WARNING: Logging"})
    EXPECT_EQ(all.find(noise), std::string::npos) << "'" << noise << "' in:\n" << all;
}

// hmr annotate-sim on a sequence run: the per-step table (--steps), and --tracks, which brings
// every person-frame under the target frame by frame and along the tracks with the studio's
// propagation and counts the corrections.
TEST(Cli, AnnotateSimStepsAndAlongTracks) {
  test::TempDir dir;
  CliRun r = runHmr("synth scene --persons 3 --frames 4 --seed 12 --clutter none --quiet --out " +
                    (dir / "seq").string());
  ASSERT_EQ(r.status, 0) << r.output;
  r = runHmr("run " + (dir / "seq").string() + " --quiet --out " + (dir / "res").string());
  ASSERT_EQ(r.status, 0) << r.output;
  const std::string input =
      " --input " + (dir / "seq").string() + " --results " + (dir / "res").string();
  r = runHmr("annotate-sim" + input + " --steps 2 --quiet --json " + (dir / "a.json").string());
  ASSERT_EQ(r.status, 0) << r.output;
  const nlohmann::json steps = readJsonFile(dir / "a.json").at("steps");
  ASSERT_EQ(steps.size(), 4U) << "engine, refit without change, 2 corrections";
  EXPECT_LE(steps[3].at("mpjpe_cm").get<double>(), steps[0].at("mpjpe_cm").get<double>());

  r = runHmr("annotate-sim" + input + " --tracks --target-cm 5 --quiet --json " +
             (dir / "t.json").string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("fewer corrections"), std::string::npos) << r.output;
  const nlohmann::json t = readJsonFile(dir / "t.json");
  for (const char* mode : {"per_frame", "per_track"}) {
    const nlohmann::json& m = t.at(mode);
    EXPECT_GT(m.at("person_frames").get<int>(), 0) << mode;
    EXPECT_GE(m.at("corrections").get<int>(), m.at("above_target_before").get<int>())
        << mode << ": every person-frame above the target needs a correction";
    if (m.at("unreached").get<int>() == 0) {
      EXPECT_LT(m.at("mpjpe_after_cm").get<double>(), 5.0) << mode;
    }
  }
  EXPECT_EQ(t.at("per_frame").at("propagations"), 0);
  EXPECT_EQ(t.at("per_frame").at("person_frames"), t.at("per_track").at("person_frames"));

  r = runHmr("annotate-sim --tracks --input " + (dir / "seq").string() + " --quiet");
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("give --input (a sequence) and --results"), std::string::npos)
      << r.output;
}

}  // namespace
}  // namespace hmr
#endif

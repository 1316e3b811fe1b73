// Runs the real `hmr` executable: `hmr run`: results, resume, shards, options and bad input.
#include <set>

#include "cli_support.h"

namespace hmr {
namespace {

TEST(Cli, RunWritesResultsResumesAndShards) {
  test::TempDir dir;
  CliRun r =
      runHmr("synth scene --persons 3 --frames 3 --seed 4 --quiet --out " + (dir / "s").string());
  ASSERT_EQ(r.status, 0) << r.output;
  const std::string run =
      "run " + (dir / "s").string() + " --quiet --heading-starts 1 --out " + (dir / "out").string();
  r = runHmr(run + " --shard 1/2");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("3 frames, 1 in this shard: 1 processed, 0 already done, 0 failed"),
            std::string::npos)
      << r.output;
  r = runHmr(run);
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("2 processed, 1 already done"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("against the ground truth of 3 frames (9 persons)"), std::string::npos)
      << r.output;
  const nlohmann::json j = readJsonFile(dir / "out/frame_000001.json");
  EXPECT_EQ(j.at("format"), "hmr-run-frame");
  EXPECT_EQ(j.at("version"), 1);
  ASSERT_FALSE(j.at("persons").empty());
  const auto& p = j.at("persons")[0];
  for (const char* key : {"box", "num_points", "distance", "joints", "global_orient", "body_pose",
                          "betas", "transl", "engine", "self_check_mpere", "seconds"})
    EXPECT_TRUE(p.contains(key)) << key;
  EXPECT_EQ(p.at("joints").size(), 24u);
  // One frame file on its own, with a seed point on the first person.
  const nlohmann::json gt = readJsonFile(dir / "s/frame_000000.gt.json");
  const auto& pelvis = gt.at("persons")[0].at("joints")[0];
  r = runHmr(fmt::format("run {} --quiet --find seeds --seed {},{},{} --out {}",
                         (dir / "s/frame_000000.pcd").string(), pelvis[0].get<double>(),
                         pelvis[1].get<double>(), pelvis[2].get<double>(), (dir / "one").string()));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(readJsonFile(dir / "one/frame_000000.json").at("persons").size(), 1u);
}

// A sequence with a crossing: every person gets a track id, tracks.json lists the tracks, the
// run prints identity counts against the generator's ids; --temporal keeps the engine's bodies
// beside the refined ones; --no-tracks leaves the frames alone; bad track options are named.
TEST(Cli, RunLinksTheFramesOfASequenceIntoTracks) {
  test::TempDir dir;
  CliRun r = runHmr("synth scene --persons 4 --crossings 1 --frames 8 --seed 12 --quiet --out " +
                    (dir / "s").string());
  ASSERT_EQ(r.status, 0) << r.output;
  const std::string run = "run " + (dir / "s").string() + " --quiet --heading-starts 1";
  r = runHmr(run + " --temporal --out " + (dir / "t").string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("tracks: "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("ID switches"), std::string::npos) << r.output;
  const nlohmann::json tracks = readJsonFile(dir / "t/tracks.json");
  EXPECT_EQ(tracks.at("format"), "hmr-tracks");
  ASSERT_EQ(tracks.at("sequences").size(), 1u);
  ASSERT_FALSE(tracks.at("sequences")[0].at("tracks").empty());
  std::set<int> ids;
  for (int f = 0; f < 8; ++f) {
    const nlohmann::json j = readJsonFile(dir / fmt::format("t/frame_{:06d}.json", f));
    for (const auto& p : j.at("persons")) {
      ASSERT_TRUE(p.contains("track_id")) << p.dump();
      ids.insert(p.at("track_id").get<int>());
      EXPECT_TRUE(p.contains("frame_body"));
    }
  }
  EXPECT_EQ(ids.size(), tracks.at("sequences")[0].at("tracks").size());
  const nlohmann::json summary = readJsonFile(dir / "t/summary_0_of_1.json");
  EXPECT_EQ(summary.at("tracking").at("tracked").at("truth_tracks"), 4);
  // Each track as motion files.
  r = runHmr("export-tracks " + (dir / "t").string() + " --out " + (dir / "e").string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_TRUE(std::filesystem::is_regular_file(dir / "e/track_1.npz")) << r.output;
  EXPECT_TRUE(std::filesystem::is_regular_file(dir / "e/track_1.bvh")) << r.output;
  r = runHmr("export-tracks " + (dir / "s").string() + " --out " + (dir / "e2").string());
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("tracks.json"), std::string::npos) << r.output;
  // Without tracks: no track id, no tracks.json.
  r = runHmr(run + " --no-tracks --out " + (dir / "n").string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "n/tracks.json"));
  EXPECT_FALSE(readJsonFile(dir / "n/frame_000003.json").at("persons")[0].contains("track_id"));
  // Bad track options name the file and the key.
  test::writeText(dir / "bad.json", "{\"gate_m\": -2}");
  r = runHmr(run + " --track-options " + (dir / "bad.json").string() + " --out " +
             (dir / "b").string());
  EXPECT_NE(r.status, 0);
  EXPECT_NE(r.output.find("gate_m"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("bad.json"), std::string::npos) << r.output;
  // A frame damaged after its result was written: the resumed run's track stage cannot read it
  // for the fit to the points, says so, and keeps that frame's bodies smoothed.
  std::filesystem::resize_file(dir / "s/frame_000003.pcd", 500);
  r = runHmr(run + " --temporal --out " + (dir / "t").string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("frame_000003.pcd"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("not fitted to their points"), std::string::npos) << r.output;
  EXPECT_FALSE(readJsonFile(dir / "t/frame_000003.json").at("persons").empty());
}

TEST(Cli, RunSurvivesSigkillAndResumesToTheSameResults) {
  test::TempDir dir;
  CliRun r =
      runHmr("synth scene --persons 2 --frames 6 --seed 8 --quiet --out " + (dir / "s").string());
  ASSERT_EQ(r.status, 0) << r.output;
  const std::string args = " --quiet --heading-starts 1 --threads 1";
  r = runHmr("run " + (dir / "s").string() + args + " --out " + (dir / "ref").string());
  ASSERT_EQ(r.status, 0) << r.output;
  // Kill runs at random moments until one gets to finish by itself.
  std::mt19937 rng(3);
  int kills = 0;
  for (int attempt = 0; attempt < 30; ++attempt) {
    const pid_t pid = fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      const std::string cmd = std::string(HMR_EXE) + " run " + (dir / "s").string() + args +
                              " --out " + (dir / "out").string() + " > /dev/null 2>&1";
      execl("/bin/sh", "sh", "-c", ("exec " + cmd).c_str(), static_cast<char*>(nullptr));
      _exit(127);
    }
    std::this_thread::sleep_for(
        std::chrono::milliseconds(std::uniform_int_distribution<int>(50, 1500)(rng)));
    kill(pid, SIGKILL);
    int status = 0;
    waitpid(pid, &status, 0);
    if (WIFEXITED(status)) {
      ASSERT_EQ(WEXITSTATUS(status), 0);
      break;
    }
    ++kills;
    // Whatever is on disk is complete: every result present parses.
    if (!std::filesystem::exists(dir / "out")) continue;  // killed before it got that far
    for (const auto& e : std::filesystem::directory_iterator(dir / "out")) {
      if (e.path().extension() == ".json" && e.path().string().find(".tmp.") == std::string::npos) {
        EXPECT_NO_THROW(readJsonFile(e.path())) << e.path();
      }
    }
  }
  EXPECT_GT(kills, 0);
  r = runHmr("run " + (dir / "s").string() + args + " --out " + (dir / "out").string());
  ASSERT_EQ(r.status, 0) << r.output;
  for (int f = 0; f < 6; ++f) {
    const std::string name = fmt::format("frame_{:06d}.json", f);
    EXPECT_EQ(withoutTimings(readJsonFile(dir / "out" / name)),
              withoutTimings(readJsonFile(dir / "ref" / name)))
        << name;
  }
  std::printf("  %d kills before a run finished\n", kills);
}

TEST(Cli, RunBadInputGivesClearMessages) {
  test::TempDir dir;
  CliRun r = runHmr("run " + (dir / "nothing").string() + " --out " + (dir / "o").string());
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("nothing: no such file or folder"), std::string::npos) << r.output;
  test::writeText(
      dir / "x.pcd",
      "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 9\nPOINTS 9\nDATA binary\n");
  r = runHmr("run " + (dir / "x.pcd").string() + " --quiet --out " + (dir / "o").string());
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("skipped x: "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("no frame of"), std::string::npos) << r.output;
  r = runHmr("run " + (dir / "x.pcd").string() + " --shard 2 --out " + (dir / "o").string());
  EXPECT_NE(r.output.find("--shard '2': expected i/N"), std::string::npos) << r.output;
  r = runHmr("run " + (dir / "x.pcd").string() + " --seed 1,2 --find seeds --out " +
             (dir / "o").string());
  EXPECT_NE(r.output.find("--seed '1,2': expected x,y,z"), std::string::npos) << r.output;
  r = runHmr("run " + (dir / "x.pcd").string() + " --seed 1,2,3 --out " + (dir / "o").string());
  EXPECT_NE(r.output.find("--seed needs --find seeds"), std::string::npos) << r.output;
}

TEST(Cli, InvalidOptionsNameTheFlag) {
  // The engine's Check() names the option field; the CLI adds the flag that sets it.
  test::TempDir dir;
  const std::string out = " --quiet --out " + (dir / "o").string();
  CliRun r = runHmr("synth persons --count 0" + out);
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("--count: count must lie in [1, 100000000] (got 0)"), std::string::npos)
      << r.output;
  r = runHmr("synth persons --distance 30:10" + out);
  EXPECT_NE(r.output.find("--distance: person.max_distance_m must lie in"), std::string::npos)
      << r.output;
  r = runHmr("synth scene --frames 0" + out);
  EXPECT_NE(r.output.find("--frames: frames must lie in [1, 100000] (got 0)"), std::string::npos)
      << r.output;
  r = runHmr("synth persons --poses eval" + out);
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(
      r.output.find("--poses 'eval': expected all, train, val, test, held-out, fifth-train or "
                    "fifth-held-out"),
      std::string::npos)
      << r.output;
  test::writeText(dir / "kp.json", R"({"joints": [[0, 0, 1]]})");
  r = runHmr("fit --keypoints " + (dir / "kp.json").string() + " --keypoint-sigma -1 --out " +
             (dir / "r.json").string());
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("--keypoint-sigma: keypoint_sigma_m must be > 0 (got -1)"),
            std::string::npos)
      << r.output;
  r = runHmr("run " + (dir / "none.pcd").string() + " --heading-starts 0" + out);
  EXPECT_NE(r.output.find("--heading-starts: pipeline.heading_starts must lie in [1, 16] (got 0)"),
            std::string::npos)
      << r.output;
}

// --max-points refuses larger frames, naming the limit given.
TEST(Cli, RunMaxPointsRefusesLargerFrames) {
  test::TempDir dir;
  CliRun r =
      runHmr("synth scene --persons 1 --frames 1 --seed 4 --quiet --out " + (dir / "s").string());
  ASSERT_EQ(r.status, 0) << r.output;
  r = runHmr("run " + (dir / "s/frame_000000.pcd").string() +
             " --quiet --heading-starts 1 --max-points 1000 --out " + (dir / "out").string());
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("points exceed the limit of 1000 points a frame"), std::string::npos)
      << r.output;
}

// Options whose effect nothing else checks: each assertion fails when the option is ignored.
TEST(Cli, RunOptionsTakeEffect) {
  HMR_SKIP_WITHOUT_SHARED_MOTIONS();
  test::TempDir dir;
  CliRun r =
      runHmr("synth scene --persons 8 --frames 1 --seed 6 --quiet --out " + (dir / "s").string());
  ASSERT_EQ(r.status, 0) << r.output;
  const std::string frame = (dir / "s/frame_000000.pcd").string();
  const std::string common = " --quiet --heading-starts 1 --threads 1 --out ";
  r = runHmr("run " + frame + common + (dir / "box").string());
  ASSERT_EQ(r.status, 0) << r.output;
  // --crop cube: a 2 m cube around the person instead of its box + 0.2 m.
  r = runHmr("run " + frame + " --crop cube" + common + (dir / "cube").string());
  ASSERT_EQ(r.status, 0) << r.output;
  const nlohmann::json box = readJsonFile(dir / "box/frame_000000.json");
  const nlohmann::json cube = readJsonFile(dir / "cube/frame_000000.json");
  ASSERT_EQ(box["persons"].size(), cube["persons"].size());
  ASSERT_FALSE(box["persons"].empty());
  // The 2 m cube holds the box + 0.2 m of these people, and more where clutter stands near
  // one (in this scene: one person, by one point, measured).
  bool larger = false;
  for (std::size_t k = 0; k < box["persons"].size(); ++k) {
    const int b = box["persons"][k]["num_points"], c = cube["persons"][k]["num_points"];
    EXPECT_GE(c, b) << "person " << k;
    larger = larger || c > b;
  }
  EXPECT_TRUE(larger) << "--crop cube gave the same crops as box crops";
  // --model: another model file (here the same model under another name) is the one used.
  const auto renamed = dir / "renamed_body.npz";
  std::filesystem::copy_file(HMR_TEST_MODEL, renamed);
  r = runHmr("run " + frame + " --model " + renamed.string() + common + (dir / "m").string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(readJsonFile(dir / "m/frame_000000.json")["body_model"], "renamed_body.npz");
  // --pose-prior and HMR_POSE_PRIOR: a file that is not a prior is refused, naming it.
  test::writeText(dir / "not_a_prior.npz", "junk");
  r = runHmr("run " + frame + " --pose-prior " + (dir / "not_a_prior.npz").string() + common +
             (dir / "p").string());
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("not_a_prior.npz"), std::string::npos) << r.output;
  r = runHmr("run " + frame + common + (dir / "p2").string(),
             "HMR_POSE_PRIOR=" + (dir / "not_a_prior.npz").string() + " ");
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("not_a_prior.npz"), std::string::npos) << r.output;
  // HMR_MODEL: the default model comes from the variable.
  r = runHmr("body --out " + (dir / "b.obj").string(),
             "HMR_MODEL=" + (dir / "missing_model.npz").string() + " ");
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("missing_model.npz"), std::string::npos) << r.output;
}

// hmr run: --no-resume recomputes finished frames (without it they are kept), --find boxes
// reconstructs exactly the annotated people in their boxes, the thread count changes nothing in
// the results, and another pose prior (--pose-prior, HMR_POSE_PRIOR) changes them.
TEST(Cli, RunNoResumeFindBoxesAndThreadsTakeEffect) {
  test::TempDir dir;
  CliRun r =
      runHmr("synth scene --persons 4 --frames 2 --seed 8 --quiet --out " + (dir / "s").string());
  ASSERT_EQ(r.status, 0) << r.output;
  const std::string run = "run " + (dir / "s").string() + " --quiet --heading-starts 1 --out ";
  r = runHmr(run + (dir / "a").string() + " --threads 1");
  ASSERT_EQ(r.status, 0) << r.output;
  const auto file = dir / "a/frame_000001.json";
  const std::string before = test::readText(file);
  nlohmann::json marked = readJsonFile(file);
  marked["id"] = "marked";
  writeJsonFile(file, marked);
  r = runHmr(run + (dir / "a").string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("0 processed, 2 already done"), std::string::npos) << r.output;
  EXPECT_EQ(readJsonFile(file)["id"], "marked")
      << "a finished frame was recomputed without --no-resume";
  r = runHmr(run + (dir / "a").string() + " --no-resume --threads 1");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("2 processed, 0 already done"), std::string::npos) << r.output;
  EXPECT_EQ(withoutTimings(readJsonFile(file)), withoutTimings(nlohmann::json::parse(before)))
      << "--no-resume recomputed the frame as before";
  // Threads: the pool has as many workers as asked, and the results are the same.
  EXPECT_NE(r.output.find("(1 worker thread)"), std::string::npos) << r.output;
  r = runHmr(run + (dir / "t2").string() + " --threads 2");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("(2 worker threads)"), std::string::npos) << r.output;
  EXPECT_EQ(withoutTimings(readJsonFile(dir / "t2/frame_000001.json")),
            withoutTimings(readJsonFile(file)));
  // --pose-prior and HMR_POSE_PRIOR: another prior gives other bodies, the same either way (with
  // an engine that fits: the default lidar-hmr, where it is built, uses no prior).
  const std::string moved = movedPosePrior(dir).string(),
                    fit = " --threads 1 --engine smplify-cloud";
  r = runHmr(run + (dir / "pf").string() + fit);
  ASSERT_EQ(r.status, 0) << r.output;
  r = runHmr(run + (dir / "pp").string() + fit + " --pose-prior " + moved);
  ASSERT_EQ(r.status, 0) << r.output;
  const nlohmann::json with_moved = withoutTimings(readJsonFile(dir / "pp/frame_000001.json"));
  EXPECT_NE(with_moved, withoutTimings(readJsonFile(dir / "pf/frame_000001.json")))
      << "--pose-prior ignored";
  r = runHmr(run + (dir / "pe").string() + fit, "HMR_POSE_PRIOR=" + moved + " ");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_EQ(withoutTimings(readJsonFile(dir / "pe/frame_000001.json")), with_moved)
      << "HMR_POSE_PRIOR ignored";
  r = runHmr(run + (dir / "t0").string() + " --threads 0");
  EXPECT_NE(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("--threads"), std::string::npos) << r.output;
  // --find boxes: one person per annotated box, in that box.
  r = runHmr(run + (dir / "boxes").string() + " --find boxes");
  ASSERT_EQ(r.status, 0) << r.output;
  const nlohmann::json gt = readJsonFile(dir / "s/frame_000000.gt.json");
  const nlohmann::json res = readJsonFile(dir / "boxes/frame_000000.json");
  ASSERT_EQ(res["persons"].size(), gt["persons"].size());
  for (const auto& p : res["persons"]) {
    bool found = false;
    for (const auto& g : gt["persons"]) {
      double d = 0;
      for (int k = 0; k < 3; ++k)
        d += std::abs(p["box"]["center"][k].get<double>() - g["box"]["center"][k].get<double>());
      found = found || d < 1e-6;
    }
    EXPECT_TRUE(found) << "a person outside the annotated boxes: " << p["box"].dump();
  }
}

// A Waymo-layout folder (pointcloud/ + keypoints_3d/, Waymo's keypoint names): the people
// found are matched to the annotated keypoints, which drive their fits; --no-keypoints fits the
// points alone.
TEST(Cli, RunUsesDatasetKeypointsUnlessNoKeypoints) {
  test::TempDir dir;
  CliRun r = runHmr("synth scene --persons 3 --frames 1 --clutter none --seed 12 --quiet --out " +
                    (dir / "s").string());
  ASSERT_EQ(r.status, 0) << r.output;
  const nlohmann::json gt = readJsonFile(dir / "s/frame_000000.gt.json");
  std::filesystem::create_directories(dir / "w/pointcloud");
  std::filesystem::create_directories(dir / "w/keypoints_3d");
  std::filesystem::copy_file(dir / "s/frame_000000.pcd", dir / "w/pointcloud/000001.pcd");
  const std::pair<const char*, int> waymo[] = {
      {"left_shoulder", 16}, {"left_elbow", 18}, {"left_wrist", 20},     {"left_hip", 1},
      {"left_knee", 4},      {"left_ankle", 7},  {"right_shoulder", 17}, {"right_elbow", 19},
      {"right_wrist", 21},   {"right_hip", 2},   {"right_knee", 5},      {"right_ankle", 8},
      {"head", 15}};
  nlohmann::json persons = nlohmann::json::array();
  std::map<int, nlohmann::json> truth;
  for (const auto& p : gt["persons"]) {
    nlohmann::json kp;
    for (const auto& [name, joint] : waymo) kp[name] = p["joints"][joint];
    persons.push_back({{"id", p["id"]}, {"keypoints", kp}});
    truth[p["id"].get<int>()] = p["joints"];
  }
  writeJsonFile(dir / "w/keypoints_3d/000001.json", {{"persons", persons}});
  const std::string run =
      "run " + (dir / "w").string() + " --engine smplify-cloud --heading-starts 1 --quiet --out ";
  // Mean joint error of the matched persons against the truth, and how many were matched.
  const auto errors = [&](const std::filesystem::path& out) {
    const nlohmann::json res = readJsonFile(out / "000001.json");
    double sum = 0;
    int matched = 0;
    for (const auto& p : res["persons"]) {
      const int id = p.value("annotation_id", -1);
      if (!truth.count(id) || !p.contains("joints")) continue;
      ++matched;
      for (int j = 0; j < 24; ++j) {
        double d2 = 0;
        for (int c = 0; c < 3; ++c)
          d2 += std::pow(p["joints"][j][c].get<double>() - truth[id][j][c].get<double>(), 2);
        sum += std::sqrt(d2) / 24;
      }
    }
    return std::make_pair(matched > 0 ? sum / matched : 1e9, matched);
  };
  r = runHmr(run + (dir / "kp").string());
  ASSERT_EQ(r.status, 0) << r.output;
  const auto [with_kp, matched] = errors(dir / "kp");
  r = runHmr(run + (dir / "nokp").string() + " --no-keypoints");
  ASSERT_EQ(r.status, 0) << r.output;
  const auto [without_kp, matched_nokp] = errors(dir / "nokp");
  EXPECT_EQ(matched, static_cast<int>(gt["persons"].size()))
      << "every person matched its keypoints";
  EXPECT_EQ(matched_nokp, matched);
  // Measured: 2.3 cm with the keypoints, 31.5 cm from the points alone (one heading start).
  EXPECT_LT(with_kp, 0.04);
  EXPECT_LT(with_kp, 0.3 * without_kp) << "keypoints: " << with_kp << " m, none: " << without_kp;
}

}  // namespace
}  // namespace hmr

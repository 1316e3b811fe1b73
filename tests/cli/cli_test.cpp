// Runs the real `hmr` executable and checks the files it writes and the messages it prints.
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <random>
#include <thread>

#include "document.h"
#include "hmr/body/model_npz.h"
#include "hmr/core/random.h"
#include "hmr/io/json_file.h"
#include "hmr/io/mesh_io.h"
#include "hmr/io/npy.h"
#include "hmr/sim/synth.h"
#include "shared_dirs.h"
#include "test_util.h"

namespace hmr {
namespace {

using CliRun = test::ShellRun;

// `env`: variable assignments for the shell, e.g. "HMR_MODEL=x.npz ".
CliRun runHmr(const std::string& args, const std::string& env = "") {
  return test::runShell(env + std::string(HMR_EXE) + " " + args);
}

const std::string kData = HMR_CLI_DATA;

// A generated sample's points as a PLY point cloud (the crop `hmr fit --points` reads).
void writeCropPly(const PersonSample& s, const std::filesystem::path& path) {
  Points3 points(static_cast<Eigen::Index>(s.points.size()), 3);
  for (std::size_t i = 0; i < s.points.size(); ++i)
    points.row(static_cast<Eigen::Index>(i)) = s.points[i].cast<double>().transpose();
  writeMesh(path, points, Faces3(0, 3));
}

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

// Every file the README names for the demo, and the figures of its examples (the body model's
// heights and poses, the crop fit, MeshIK), with or without the shared motion clips (the crop
// is a clip's frame with them, a procedural pose without; both measured: crop MPVPE 2.4 / 3.0 cm,
// MeshIK 0.71 / 0.67 cm and MPERE 0.035 / 0.032).
TEST(Cli, DemoWritesEveryFileTheReadmeNamesAndItsExampleFigures) {
  test::TempDir dir;
  const CliRun r = runHmr("demo --out " + (dir / "demo").string());
  ASSERT_EQ(r.status, 0) << r.output;
  const std::filesystem::path out = dir / "demo";
  std::vector<std::string> files = {"rest.obj", "crop_points.ply", "crop_fit.obj", "crop_truth.obj"};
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
  for (const char* line : {"rest.obj            height 1.699 m", "beta0_minus2.obj    height 1.509 m",
                           "beta0_plus2.obj     height 1.890 m",
                           "walk.obj            MPERE vs rest 0.0203, MPJPE vs rest 21.2 cm"})
    EXPECT_NE(r.output.find(line), std::string::npos) << line << "\n" << r.output;
  double fit_mpvpe = 0, fit_mpere = 0, ik_mpvpe = 0, ik_mpere = 0;
  const auto fit_at = r.output.find("(2 cm noise): MPVPE");
  const auto ik_at = r.output.find("with 1 cm noise: MPVPE");
  ASSERT_NE(fit_at, std::string::npos) << r.output;
  ASSERT_NE(ik_at, std::string::npos) << r.output;
  ASSERT_EQ(std::sscanf(r.output.c_str() + fit_at, "(2 cm noise): MPVPE %lf cm, MPERE %lf", &fit_mpvpe, &fit_mpere), 2);
  ASSERT_EQ(std::sscanf(r.output.c_str() + ik_at, "with 1 cm noise: MPVPE %lf cm, MPERE %lf", &ik_mpvpe, &ik_mpere), 2);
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
  // stay near what is measured (a 3 cm margin for noise). With the learned engine (the default where it
  // is built: lidar-hmr with the shipped weights): MPJPE 7.6, PA-MPJPE 5.4, MPVPE 8.3 cm.
  // With Smplify-Cloud alone (builds without it, e.g. the sanitizer's): 20.8, 11.6, 21.9 cm.
  double mpjpe = 0, pa = 0, mpvpe = 0;
  const auto at = r.output.find("bodies     MPJPE");
  ASSERT_NE(at, std::string::npos) << r.output;
  ASSERT_EQ(std::sscanf(r.output.c_str() + at, "bodies     MPJPE %lf cm, PA-MPJPE %lf cm, MPVPE %lf cm", &mpjpe, &pa, &mpvpe), 3)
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

// Strips what differs between runs (timings) from a result.
nlohmann::json withoutTimings(nlohmann::json j) {
  j.erase("timings_ms");
  for (auto& p : j.at("persons")) {
    p.erase("seconds");
    if (p.contains("fit")) p["fit"].erase("seconds");
  }
  return j;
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
  r = runHmr("synth persons --poses test" + out);
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("--poses 'test': expected all, train or held-out"), std::string::npos)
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

// --clutter chooses what stands beside the people; train-verifier writes a verifier that hmr run
// takes with --verifier (and none turns verification off).
TEST(Cli, SceneClutterAndTheVerifierCommand) {
  test::TempDir dir;
  std::map<std::string, std::uintmax_t> bytes;
  for (const char* clutter : {"none", "boxes", "street"}) {
    const auto out = dir / clutter;
    const CliRun r = runHmr(std::string("synth scene --persons 2 --frames 1 --seed 5 --quiet --clutter ") +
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
  EXPECT_NE(r.output.find("--clutter: forest not in {none,boxes,street}"), std::string::npos) << r.output;

  const auto v = dir / "v.json";
  r = runHmr("train-verifier --scenes 3 --frames 1 --persons 4 --quiet --out " + v.string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("val: "), std::string::npos) << r.output;
  const nlohmann::json trained = readJsonFile(v);
  EXPECT_EQ(trained.at("format"), "hmr-person-verifier");
  EXPECT_EQ(trained.at("trained_on").at("scenes"), 3);
  const std::string run = "run " + (dir / "street").string() + " --engine smplify-cloud --heading-starts 1 --quiet";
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
  r = runHmr(run + " --verifier " + (dir / "missing.json").string() + " --out " + (dir / "r3").string());
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("missing.json"), std::string::npos) << r.output;
  r = runHmr("train-verifier --scenes 1 --quiet --out " + v.string());
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("--scenes: at least 2"), std::string::npos) << r.output;
}

// Two .npz files hold the same arrays (names, dtypes, shapes) with values within `tolerance`
// (absolute). Byte equality is not asked: glibc picks its libm kernels by the CPU (FMA, AVX-512),
// so the same binary and inputs differ in the last bits from one machine to the next (seen
// here: 7e-13 in OpenBody's template, 5e-6 in 205 of its joint-regressor weights, 3e-12 in the
// prior's precision factors).
void expectNpzClose(const std::filesystem::path& built, const std::filesystem::path& shipped,
                    double tolerance, const std::string& stale) {
  const NpzArchive a = readNpz(built), b = readNpz(shipped);
  ASSERT_EQ(a.size(), b.size()) << stale;
  for (const auto& [name, x] : b) {
    ASSERT_TRUE(a.count(name)) << name << " is missing; " << stale;
    const NpyArray& y = a.at(name);
    ASSERT_EQ(x.shape, y.shape) << name << "; " << stale;
    ASSERT_EQ(x.dtype, y.dtype) << name << "; " << stale;
    if (x.dtype != DType::kFloat64 && x.dtype != DType::kFloat32) {
      EXPECT_TRUE(x.bytes == y.bytes) << name << "; " << stale;
      continue;
    }
    const std::vector<double> u = x.values<double>(), v = y.values<double>();
    double worst = 0;
    for (std::size_t i = 0; i < u.size(); ++i) worst = std::max(worst, std::abs(u[i] - v[i]));
    EXPECT_LE(worst, tolerance) << name << ": largest difference; " << stale;
  }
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

// The studio's correction refit and `hmr fit --init` are one function with one set of defaults:
// a person corrected in the document, exported as the studio exports it, refitted by the
// command line from those files, gives the same body to 1e-6 m.
TEST(Cli, FitInitReproducesTheStudiosRefit) {
  test::TempDir dir;
  auto model = std::make_shared<const BodyModel>(loadBodyModel(HMR_TEST_MODEL));
  auto prior = std::make_shared<const PosePrior>(PosePrior::load(std::string(HMR_SOURCE_RESOURCES) + "/pose_prior.npz"));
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
  const CliRun r = runHmr("fit --init " + (dir / "f_person3_engine.json").string() + " --keypoints " +
                          (dir / "f_person3_keypoints.json").string() + " --points " +
                          (dir / "f_person3_points.pcd").string() + " --out " + (dir / "cli.json").string());
  ASSERT_EQ(r.status, 0) << r.output;
  const nlohmann::json cli = readJsonFile(dir / "cli.json");
  double worst = 0;
  for (int k = 0; k < kNumJoints; ++k) {
    for (int c = 0; c < 3; ++c)
      worst = std::max(worst, std::abs(cli["joints"][static_cast<std::size_t>(k)][static_cast<std::size_t>(c)].get<double>() -
                                       p.result.joints(k, c)));
  }
  EXPECT_LT(worst, 1e-6) << "largest joint coordinate difference, m; studio " << p.result.fit.points_used << " points, " << p.result.fit.iterations << " iterations, " << p.result.fit.message << "; cli " << cli["summary"].dump();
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
  const Points3 truth =
      loadBodyModel(HMR_TEST_MODEL).forward(s.params).vertices * turn.transpose();
  ASSERT_EQ(mesh.vertices.rows(), truth.rows());
  EXPECT_LT((mesh.vertices - truth).cwiseAbs().maxCoeff(), 1e-4);  // OBJ's printed digits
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

// Another valid pose prior: the shipped one with every component's mean moved by 0.4 rad.
std::filesystem::path movedPosePrior(const test::TempDir& dir) {
  NpzArchive prior = readNpz(std::filesystem::path(HMR_TEST_RESOURCES) / "pose_prior.npz");
  std::vector<double> means = prior.at("means").values<double>();
  for (double& v : means) v += 0.4;
  prior["means"] = NpyArray::fromValues(prior.at("means").shape, means);
  const std::filesystem::path file = dir / "moved_prior.npz";
  writeNpz(file, prior);
  return file;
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

// hmr run: --no-resume recomputes finished frames (without it they are kept), --find boxes
// reconstructs exactly the annotated people in their boxes, the thread count changes nothing in
// the results, and another pose prior (--pose-prior, HMR_POSE_PRIOR) changes them.
TEST(Cli, RunNoResumeFindBoxesAndThreadsTakeEffect) {
  test::TempDir dir;
  CliRun r = runHmr("synth scene --persons 4 --frames 2 --seed 8 --quiet --out " + (dir / "s").string());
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
  EXPECT_EQ(readJsonFile(file)["id"], "marked") << "a finished frame was recomputed without --no-resume";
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
  EXPECT_EQ(withoutTimings(readJsonFile(dir / "t2/frame_000001.json")), withoutTimings(readJsonFile(file)));
  // --pose-prior and HMR_POSE_PRIOR: another prior gives other bodies, the same either way (with
  // an engine that fits: the default lidar-hmr, where it is built, uses no prior).
  const std::string moved = movedPosePrior(dir).string(), fit = " --threads 1 --engine smplify-cloud";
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
      for (int k = 0; k < 3; ++k) d += std::abs(p["box"]["center"][k].get<double>() - g["box"]["center"][k].get<double>());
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
      {"left_shoulder", 16}, {"left_elbow", 18},  {"left_wrist", 20},  {"left_hip", 1},
      {"left_knee", 4},      {"left_ankle", 7},   {"right_shoulder", 17}, {"right_elbow", 19},
      {"right_wrist", 21},   {"right_hip", 2},    {"right_knee", 5},   {"right_ankle", 8},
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
  const std::string run = "run " + (dir / "w").string() +
                          " --engine smplify-cloud --heading-starts 1 --quiet --out ";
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
  EXPECT_EQ(matched, static_cast<int>(gt["persons"].size())) << "every person matched its keypoints";
  EXPECT_EQ(matched_nokp, matched);
  // Measured: 2.3 cm with the keypoints, 31.5 cm from the points alone (one heading start).
  EXPECT_LT(with_kp, 0.04);
  EXPECT_LT(with_kp, 0.3 * without_kp) << "keypoints: " << with_kp << " m, none: " << without_kp;
}

TEST(Cli, TrainPosePriorReproducesTheShippedPrior) {
  HMR_SKIP_WITHOUT_SHARED_MOTIONS();
  test::TempDir dir;
  const CliRun r = runHmr("train-pose-prior --out " + (dir / "prior.npz").string());
  ASSERT_EQ(r.status, 0) << r.output;
  expectNpzClose(dir / "prior.npz", std::string(HMR_SOURCE_RESOURCES) + "/pose_prior.npz", 1e-9,
                 "resources/pose_prior.npz is not what `hmr train-pose-prior` makes now: regenerate it");
}

}  // namespace
#ifdef HMR_HAVE_NET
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
  CliRun r = runHmr("train --config " + (dir / "tiny.json").string() + " --out " + (dir / "run").string() + " --quiet");
  ASSERT_EQ(r.status, 0) << r.output;
  ASSERT_TRUE(std::filesystem::exists(dir / "run" / "weights.pt")) << r.output;
  const std::string weights = " --weights " + (dir / "run" / "weights.pt").string();
  r = runHmr("synth persons --count 12 --seed 9 --out " + (dir / "data").string() + " --quiet");
  ASSERT_EQ(r.status, 0) << r.output;
  writeCropPly(PersonDataset::open(dir / "data").get("train", 0), dir / "crop.ply");

  r = runHmr("infer --points " + (dir / "crop.ply").string() + " --out " + (dir / "infer.json").string() +
             " --mesh " + (dir / "infer.obj").string() + weights);
  ASSERT_EQ(r.status, 0) << r.output;
  const nlohmann::json inf = readJsonFile(dir / "infer.json");
  for (const char* k : {"global_orient", "body_pose", "betas", "transl", "joints", "prn_joints", "timings_ms"})
    EXPECT_TRUE(inf.contains(k)) << k;
  EXPECT_EQ(inf.at("prn_joints").size(), 15U);
  EXPECT_EQ(readMesh(dir / "infer.obj").vertices.rows(), loadBodyModel(HMR_TEST_MODEL).numVertices());

  r = runHmr("eval --data " + (dir / "data").string() + " --split train --count 2 --no-smplify --decompose --quiet --json " +
             (dir / "eval.json").string() + weights);
  ASSERT_EQ(r.status, 0) << r.output;
  const nlohmann::json ev = readJsonFile(dir / "eval.json");
  for (const char* row : {"PRN", "PRN+MRN", "LiDAR-HMR", "LiDAR-HMR+fit"}) {
    ASSERT_TRUE(ev.at("rows").contains(row)) << row;
    EXPECT_EQ(ev["rows"][row]["all"]["persons"], 2) << row;
    for (const char* bin : {"<50", "50-100", "100-300", ">300"}) EXPECT_TRUE(ev["rows"][row].contains(bin));
  }
  EXPECT_TRUE(ev["rows"]["PRN"]["all"]["mpvpe_cm"].is_null()) << "PRN gives joints only";
  EXPECT_TRUE(ev["rows"]["LiDAR-HMR"]["all"]["mpvpe_cm"].is_number());
  EXPECT_FALSE(ev["rows"].contains("Smplify-Cloud"));
  // --decompose: the true pose (its root joint where the truth has it) leaves only the shape's
  // error, a few cm at most, whatever the tiny network's betas.
  for (const char* row : {"true pose, mean shape", "true pose, LiDAR-HMR shape", "LiDAR-HMR pose, true shape"}) {
    ASSERT_TRUE(ev.at("rows").contains(row)) << row;
    EXPECT_TRUE(ev["rows"][row]["all"]["mpere"].is_number()) << row;
  }
  EXPECT_LT(ev["rows"]["true pose, mean shape"]["all"]["mpjpe_cm"].get<double>(), 6.0);

  // hmr run with the learned engines (run in hmr-net): every person says which engine made it.
  r = runHmr("synth scene --persons 2 --frames 1 --seed 4 --quiet --out " + (dir / "scene").string());
  ASSERT_EQ(r.status, 0) << r.output;
  for (const char* engine : {"lidar-hmr", "lidar-hmr+fit"}) {
    const auto out = dir / (std::string("run_") + engine);
    // A two-step network's bodies explain few points: keep every candidate.
    r = runHmr("run " + (dir / "scene").string() + " --out " + out.string() + " --engine " + engine +
               weights + " --min-person-score 0 --quiet");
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
  r = runHmr("infer --points " + (dir / "crop.ply").string() + " --out x.json --weights " + (dir / "tiny.json").string());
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
  CliRun r = runHmr("synth scene --persons 6 --frames 2 --seed 31 --quiet --out " + (dir / "s").string());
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
#endif

}  // namespace hmr

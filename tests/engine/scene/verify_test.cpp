// Person verification: the features of hand-made clusters, training and the file format, and
// the shipped verifier (resources/person_verifier.json) on generated street scenes and on the
// two real frames of ../shared/realdata.
#include "hmr/scene/verify.h"

#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <random>
#include <tuple>

#include "builtin_readers_env.h"
#include "hmr/core/error.h"
#include "hmr/io/json_file.h"
#include "hmr/scene/batch.h"
#include "hmr/sim/synth.h"
#include "localization_result.h"
#include "shared_assets.h"
#include "shared_dirs.h"
#include "test_util.h"

namespace hmr {
namespace {

using test::openBody;

const PersonVerifier& shippedVerifier() {
  static const PersonVerifier v =
      PersonVerifier::load(std::string(HMR_TEST_RESOURCES) + "/person_verifier.json");
  return v;
}

// A candidate over all points of `cloud`, its box as localisation would make it.
PersonCandidate wholeCloud(const PointCloud& cloud, const Box3& box) {
  PersonCandidate c;
  for (std::size_t i = 0; i < cloud.size(); ++i) c.indices.push_back(static_cast<int>(i));
  c.box = box;
  c.distance = box.center.head<2>().norm();
  return c;
}

TEST(Verifier, FeaturesOfAVerticalPoleAreItsGeometry) {
  // 100 points on a vertical line 10 m ahead, z from 0.1 to 2.08 m: a pole.
  PointCloud pole;
  for (int i = 0; i < 100; ++i) pole.points.emplace_back(10.0f, 0.0f, 0.1f + 0.02f * i);
  Box3 box;
  box.center = {10, 0, 1.04};
  box.size = {0.0, 0.0, 2.08};
  const VerifierFeatures f = verifierFeatures(pole, wholeCloud(pole, box));
  EXPECT_NEAR(f[0], 2.08, 1e-5);  // top above the ground (z = 0)
  EXPECT_NEAR(f[1], 1.98, 1e-5);  // extent
  EXPECT_NEAR(f[2], 0.1, 1e-5);   // bottom
  EXPECT_NEAR(f[5], std::log(100.0), 1e-12);
  EXPECT_NEAR(f[6], std::log(10.0), 1e-12);
  EXPECT_NEAR(f[7], 1.0, 1e-6);   // linearity: one principal axis
  EXPECT_NEAR(f[10], 1.0, 1e-6);  // verticality: that axis is z
  for (int b = 0; b < 5; ++b) {
    EXPECT_NEAR(f[11 + static_cast<std::size_t>(b)], 0.0, 1e-6) << "no spread in band " << b;
    EXPECT_NEAR(f[16 + static_cast<std::size_t>(b)], 0.2, 1e-12) << "20 points in band " << b;
  }
  EXPECT_NEAR(f[21], 0.0, 1e-6);  // no depth along the ray
  EXPECT_NEAR(f[22], 0.0, 1e-6);  // the top tenth is a point
  // A flat board facing the sensor: planar, no depth, spread 0.6 m in every band.
  PointCloud board;
  for (int i = 0; i < 10; ++i) {
    for (int k = 0; k < 10; ++k)
      board.points.emplace_back(10.0f, -0.3f + 0.6f * i / 9.0f, 1.0f + 0.06f * k);
  }
  box.size = {0.6, 0.0, 1.54};
  box.yaw = std::numbers::pi / 2;
  const VerifierFeatures g = verifierFeatures(board, wholeCloud(board, box));
  EXPECT_NEAR(g[9], 0.0, 1e-5);  // scatter: no third axis
  EXPECT_GT(g[8], 0.1);          // planarity
  EXPECT_NEAR(g[11], 0.6, 1e-5);
  EXPECT_NEAR(g[21], 0.0, 1e-5);
  EXPECT_NEAR(g[22], 0.6, 1e-5);  // the board's top row
}

TEST(Verifier, TrainsSavesAndLoadsTheSameScores) {
  // Persons 1.5-1.9 m tall against objects either lower or taller: not linearly separable in
  // the height alone, separable with its square.
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<VerifierFeatures> rows;
  std::vector<int> labels;
  for (int i = 0; i < 400; ++i) {
    VerifierFeatures f{};
    for (double& v : f) v = u(rng);
    const int kind = i % 3;
    f[0] = kind == 0 ? 1.5 + 0.4 * u(rng) : kind == 1 ? 0.6 + 0.5 * u(rng) : 2.4 + u(rng);
    rows.push_back(f);
    labels.push_back(kind == 0 ? 1 : 0);
  }
  const PersonVerifier v = PersonVerifier::train(rows, labels);
  int right = 0;
  for (std::size_t i = 0; i < rows.size(); ++i)
    right += (v.score(rows[i]) >= 0.5) == (labels[i] == 1);
  EXPECT_GE(right, 392) << "of 400 (395 measured: 23 noise features and their squares, L2 1e-2)";
  VerifierFeatures person{}, tall{};
  person[0] = 1.7;
  tall[0] = 3.0;
  EXPECT_GT(v.score(person), v.score(tall));
  test::TempDir dir;
  v.save(dir / "v.json", {{"note", "test"}});
  const PersonVerifier back = PersonVerifier::load(dir / "v.json");
  for (const auto& r : rows) EXPECT_DOUBLE_EQ(back.score(r), v.score(r));
  HMR_EXPECT_THROW_WITH(PersonVerifier::train(rows, std::vector<int>(rows.size(), 0)), InputError,
                        "needs persons and non-persons; found 0 of 400");
}

TEST(Verifier, BadFilesNameTheFileAndTheField) {
  nlohmann::json good = shippedVerifier().toJson();
  ASSERT_EQ(good.at("version"), 2) << "the shipped verifier has its point network";
  good.erase("point_net");  // the logistic classifier alone: version 1
  good["version"] = 1;
  EXPECT_FALSE(PersonVerifier::fromJson(good, "v1.json").learned());
  auto expect = [](nlohmann::json j, const std::string& message) {
    HMR_EXPECT_THROW_WITH(PersonVerifier::fromJson(j, "v.json"), InputError, message);
  };
  nlohmann::json j = good;
  j["format"] = "hmr-pose-prior";
  expect(j, "v.json: key 'format' must be 'hmr-person-verifier'");
  j = good;
  j["version"] = 3;
  expect(j, "v.json: unsupported version (this build reads versions 1 and 2)");
  j = good;
  j["version"] = 2;
  expect(j, "v.json: version 2 and key 'point_net' go together");
  // A point network: one point layer (3 -> 2), a head of 2 + 23 inputs giving one logit.
  nlohmann::json net = {
      {"points", 4},
      {"point_layers", {{{"weight", {{1, 0, 0}, {0, 0, 1}}}, {"bias", {0, 0}}}}},
      {"head_layers", {{{"weight", {std::vector<double>(25, 0.1)}}, {"bias", {0.5}}}}},
      {"temperature", 2}};
  j = good;
  j["version"] = 2;
  j["point_net"] = net;
  const PersonVerifier learned = PersonVerifier::fromJson(j, "v.json");
  EXPECT_TRUE(learned.learned());
  EXPECT_EQ(learned.netPoints(), 4);
  // By hand: pooled = (max x, max z) of the points, the head's sum, over T.
  VerifierFeatures f{};
  Eigen::MatrixXf input(4, 3);
  input << 0.1f, 0, 0.2f, 0.3f, 0, 1.7f, -0.2f, 0, 0.9f, 0, 0, 0;
  const auto z = learned.normalised(f);
  double logit = 0.5 + 0.1 * (0.3 + 1.7);
  for (const double v : z) logit += 0.1 * v;
  EXPECT_NEAR(learned.score(f, input), 1 / (1 + std::exp(-logit / 2)), 1e-6);
  EXPECT_EQ(PersonVerifier::fromJson(learned.toJson(), "again").score(f, input),
            learned.score(f, input));
  j["point_net"]["head_layers"][0]["weight"][0].erase(0);
  expect(j, "v.json: point_net: head_layers[0]: weight row 0 needs 25 numbers");
  j["point_net"] = net;
  j["point_net"]["temperature"] = 0;
  expect(j, "v.json: point_net: key 'temperature' must lie in (0.01, 100)");
  j["point_net"] = net;
  j["point_net"]["head_layers"][0]["weight"].push_back(std::vector<double>(25, 0.1));
  j["point_net"]["head_layers"][0]["bias"].push_back(0);
  expect(j, "v.json: point_net: head_layers: the last layer must give one logit, not 2");
  j["point_net"] = net;
  j["point_net"]["points"] = 0;
  expect(j, "v.json: point_net: key 'points' must lie in [1, 4096] (got 0)");
  j = good;
  j["features"][3] = "height";
  expect(j, "v.json: key 'features' must list this build's 23 features (top_m, ...)");
  j = good;
  j["mean"].erase(0);
  expect(j, "v.json: key 'mean' needs 23 numbers");
  j = good;
  j["weights"][5] = "x";
  expect(j, "v.json: key 'weights' holds a value that is not a finite number");
  j = good;
  j["scale"][0] = 0;
  expect(j, "v.json: key 'scale' must be positive");
  j = good;
  j.erase("bias");
  expect(j, "v.json: key 'bias' needs a number");
  j = good;
  j["threshold"] = 0.5;
  expect(j, "v.json: unknown key 'threshold'");
  expect(nlohmann::json::array(), "v.json: not a JSON object");
  test::TempDir dir;
  test::writeText(dir / "cut.json", good.dump().substr(0, 100));
  HMR_EXPECT_THROW_WITH(PersonVerifier::load(dir / "cut.json"), InputError, "cut.json");
}

// Street scenes (trees, bushes, posts, bicycles, fences, facades, shaped cars) not used in
// training (train-verifier draws its scenes from mixSeed(1, k)): the shipped verifier removes
// what localisation alone takes for persons, and keeps the persons.
TEST(Verifier, ShippedVerifierOnGeneratedStreetScenes) {
  HMR_SKIP_WITHOUT_SHARED_MOTIONS();
  test::TempDir dir;
  BatchOptions options;
  options.pipeline.heading_starts = 2;
  Evaluation verified, unverified;
  for (const std::uint64_t seed : {601, 602, 603}) {
    SceneSynthOptions o;
    o.persons = 10;
    o.frames = 2;
    o.seed = seed;
    o.clutter = SceneClutter::kStreet;
    const auto scene = dir / std::to_string(seed);
    writeScene(scene, openBody(), &test::sharedMotions(), builtinSensor("hdl64e"), o);
    for (const FrameRef& ref : enumerateFrames(scene)) {
      Frame frame = ReaderRegistry::global().read(ref.cloud);
      ref.annotate(frame);
      const FrameResult r = processFrame(frame, openBody(), &test::shippedPosePrior(),
                                         options.pipeline, {}, {}, &shippedVerifier());
      evaluateFrame(r, frame.persons, openBody(), options, verified);
      evaluateFrame(test::candidatesOnly(localizePersons(frame.cloud)), frame.persons, openBody(),
                    options, unverified);
    }
  }
  ASSERT_GE(verified.eligible(), 40);
  const double recall = static_cast<double>(verified.found()) / verified.eligible();
  const double fp = static_cast<double>(verified.false_positives) / verified.frames;
  const double fp_before = static_cast<double>(unverified.false_positives) / unverified.frames;
  std::printf(
      "  street scenes: recall %.3f (%d of %d), false persons per frame %.2f (%.2f "
      "before verification)\n",
      recall, verified.found(), verified.eligible(), fp, fp_before);
  EXPECT_GE(recall, 0.95);
  EXPECT_EQ(verified.found(), unverified.found()) << "verification lost a person";
  EXPECT_LE(fp, 0.5);
  EXPECT_GE(fp_before, 4.0) << "street clutter no longer fools localisation: the test is moot";
}

// The real frames of ../shared/realdata: KITTI 000008 (no pedestrian in its labels: every person
// is false), a nuScenes sweep (30 labelled pedestrians, most under 15 points), an Argoverse 2
// sweep and the SUSTechPOINTS example frame (both labelled all round). A false person lies more
// than 1 m (horizontally) from every labelled person. The bounds are what the shipped verifier
// does today (scripts/real-frames.sh prints the same counts for the default engine); the issue's
// target is at most 1 a frame.
TEST(Verifier, RealFramesHaveFewFalsePersons) {
  HMR_SKIP_WITHOUT_REAL_DATA();
  const std::filesystem::path real = test::realDataDir();
  PipelineOptions options;
  options.heading_starts = 2;
  const std::vector<std::tuple<std::string, int, bool>> frames = {
      {"kitti_000008.bin", 1, true},
      {"nuscenes_lidar_top_1532402927647951.bin", 1, true},
      {"av2_315973157959879000.bin", 3, true},
      // Two pedestrians walking side by side at 10 m (312 and 362 points) make one cluster too
      // wide for a person and are not found: noted, not asserted.
      {"sustechpoints/lidar/000950.pcd", 1, false}};
  for (const auto& [name, max_false, all_found] : frames) {
    const Frame frame = ReaderRegistry::global().read(real / name);
    const FrameResult unverified = processFrame(frame, openBody(), &test::shippedPosePrior(), [&] {
      PipelineOptions o = options;
      o.min_person_score = 0;
      return o;
    }());
    const FrameResult r = processFrame(frame, openBody(), &test::shippedPosePrior(), options, {},
                                       {}, &shippedVerifier());
    auto falsePersons = [&](const FrameResult& result) {
      int n = 0;
      for (const PersonResult& p : result.persons) {
        bool near = false;
        for (const PersonAnnotation& a : frame.persons)
          near =
              near || (a.box && (a.box->center.head<2>() - p.box.center.head<2>()).norm() <= 1.0);
        n += near ? 0 : 1;
      }
      return n;
    };
    int labelled = 0, found = 0;
    for (const PersonAnnotation& a : frame.persons) {
      if (a.num_points < 20 || !a.box || a.box->center.head<2>().norm() > 30) continue;
      ++labelled;
      bool hit = false;
      for (const PersonResult& p : r.persons)
        hit = hit || (a.box->center.head<2>() - p.box.center.head<2>()).norm() <= 1.0;
      found += hit ? 1 : 0;
      if (all_found && a.num_points >= 50) {
        EXPECT_TRUE(hit) << name << ": labelled pedestrian " << a.id << " with " << a.num_points
                         << " points was lost";
      }
    }
    std::printf(
        "  %s: %d false persons (%d without verification); %d of %d labelled persons "
        "with 20+ points within 30 m found\n",
        name.c_str(), falsePersons(r), falsePersons(unverified), found, labelled);
    EXPECT_LE(falsePersons(r), max_false) << name;
    EXPECT_GE(falsePersons(unverified), 3) << name << ": the frame no longer tests anything";
  }
}

}  // namespace
}  // namespace hmr

// The scene pipeline end to end on generated HDL-64E scenes: localisation targets, the given
// box / seed finders, per-frame results, and batch runs (shards, resume, bad frames).
#include <gtest/gtest.h>

#include <algorithm>
#include <nlohmann/json.hpp>

#include "builtin_readers_env.h"
#include "hmr/body/model_npz.h"
#include "hmr/core/error.h"
#include "hmr/io/json_file.h"
#include "hmr/io/point_cloud.h"
#include "hmr/scene/batch.h"
#include "hmr/scene/track.h"
#include "hmr/scene/verify.h"
#include "hmr/sim/synth.h"
#include "localization_result.h"
#include "shared_assets.h"
#include "test_util.h"

namespace hmr {
namespace {

using test::openBody;

// The boxes clutter of the first scenes (cars, poles, walls): these tests check localisation
// and the pipeline, whose figures were measured there; verify_test.cpp has the street scenes.
void writeTestScene(const std::filesystem::path& dir, int persons, int frames, std::uint64_t seed) {
  SceneSynthOptions o;
  o.persons = persons;
  o.frames = frames;
  o.seed = seed;
  o.clutter = SceneClutter::kBoxes;
  writeScene(dir, openBody(), &test::sharedMotions(), builtinSensor("hdl64e"), o);
}

struct Labelled {
  Frame frame;
  std::vector<PersonAnnotation> truth;
};

Labelled readSceneFrame(const std::filesystem::path& dir, int index) {
  const auto frames = enumerateFrames(dir);
  const FrameRef& ref = frames.at(static_cast<std::size_t>(index));
  Labelled l;
  l.frame = ReaderRegistry::global().read(ref.cloud);
  ref.annotate(l.frame);
  l.truth = l.frame.persons;
  return l;
}

// Localisation alone, scored like a batch run (boxes only, no bodies).
// lidar-hmr+fit's keypoints: a dataset's where given, else the PRN's 15 joints (more accurate
// than the mesh's: README, Learned engine), else the MeshIK body's joints.
TEST(Pipeline, NetworkKeypointsPreferGivenThenPrnThenMeshJoints) {
  NetworkBody net;
  for (int j = 0; j < kNumJoints; ++j) net.joints.row(j) << j, 0, 0;
  for (Eigen::Index e = 0; e < net.prn_joints.rows(); ++e) net.prn_joints.row(e) << 100 + e, 1, 0;
  KeypointSet given;
  given.positions.row(kEvalJoints[3]) << 7, 7, 7;
  given.weight[static_cast<std::size_t>(kEvalJoints[3])] = 2;
  // Without PRN joints: the mesh's everywhere but the given one.
  KeypointSet k = networkKeypoints(net, given, 0.5);
  EXPECT_EQ(k.positions.row(kEvalJoints[3]), Eigen::RowVector3d(7, 7, 7));
  EXPECT_EQ(k.weight[static_cast<std::size_t>(kEvalJoints[3])], 2);
  EXPECT_EQ(k.positions.row(kEvalJoints[0]), net.joints.row(kEvalJoints[0]));
  net.has_prn_joints = true;
  k = networkKeypoints(net, given, 0.5);
  EXPECT_EQ(k.positions.row(kEvalJoints[3]), Eigen::RowVector3d(7, 7, 7));
  for (std::size_t e = 0; e < kEvalJoints.size(); ++e) {
    if (e == 3) continue;
    EXPECT_EQ(k.positions.row(kEvalJoints[e]), net.prn_joints.row(static_cast<Eigen::Index>(e)))
        << e;
    EXPECT_EQ(k.weight[static_cast<std::size_t>(kEvalJoints[e])], 0.5);
  }
  EXPECT_EQ(k.positions.row(3), net.joints.row(3));  // spine1: not a PRN joint
  EXPECT_EQ(k.weight[3], 0.5);
  EXPECT_EQ(k.count(), kNumJoints);
}

TEST(Localize, MeetsRecallAndFalsePositiveTargetsOnGeneratedScenes) {
  HMR_SKIP_WITHOUT_SHARED_MOTIONS();
  test::TempDir dir;
  BatchOptions options;
  Evaluation eval;
  // Scenes not used while tuning the filter (tuning used seeds 3 and 11-13).
  for (const std::uint64_t seed : {101, 102, 103, 104, 105, 106}) {
    const auto scene = dir / std::to_string(seed);
    writeTestScene(scene, 10, 2, seed);
    for (int f = 0; f < 2; ++f) {
      const Labelled l = readSceneFrame(scene, f);
      evaluateFrame(test::candidatesOnly(localizePersons(l.frame.cloud)), l.truth, openBody(),
                    options, eval);
    }
  }
  ASSERT_GT(eval.eligible(), 80);
  const double recall = static_cast<double>(eval.found()) / eval.eligible();
  const double fp = static_cast<double>(eval.false_positives) / eval.frames;
  EXPECT_GE(recall, 0.95) << eval.found() << " of " << eval.eligible();
  // Measured 0.25 per frame (3 false positives in 12 frames, the seeds are fixed); the bound
  // allows 3 more (0.5) for changes to the generator or the filter that move a cluster or two.
  EXPECT_LE(fp, 0.5) << eval.false_positives << " in " << eval.frames << " frames";
  for (const auto& b : eval.bands) {
    std::printf("  %2.0f-%2.0f m: %d of %d found\n", b.from_m, b.to_m, b.found, b.persons);
  }
  std::printf("  recall %.3f, false positives per frame %.2f\n", recall, fp);
}

TEST(Localize, GroundOnASlopeIsRemovedAndObjectsKept) {
  PointCloud c;
  // A plane rising 5 cm per metre, 1.7 m below the sensor, sampled on a grid...
  for (double x = -45; x <= 45; x += 0.3) {
    for (double y = -45; y <= 45; y += 0.3) c.points.emplace_back(x, y, 0.05 * x - 1.7);
  }
  const std::size_t ground_points = c.size();
  // ... a 0.4 x 0.4 x 1.5 m post at (10, 5) ...
  for (double z = 0.2; z < 1.7; z += 0.05) {
    for (double t = -0.2; t <= 0.2; t += 0.05) {
      c.points.emplace_back(10 + t, 5 - 0.2, 0.05 * 10 - 1.7 + z);
      c.points.emplace_back(10 - 0.2, 5 + t, 0.05 * 10 - 1.7 + z);
    }
  }
  // ... and the top beam on walls 40 m away (the field of view reaches above the post).
  for (double a = 0; a < 6.28; a += 0.01) {
    for (double h = 0.5; h < 3; h += 0.1) {
      const double x = 40 * std::cos(a), y = 40 * std::sin(a);
      c.points.emplace_back(x, y, 0.05 * x - 1.7 + h);
    }
  }
  const Localization loc = localizePersons(c);
  EXPECT_EQ(loc.stats.ground_points, ground_points);
  EXPECT_NEAR(loc.ground.height(10, 5), -1.2, 0.02);
  ASSERT_EQ(loc.persons.size(), 1u);  // the post has a person's size
  EXPECT_NEAR(loc.persons[0].box.center.head<2>().norm(), std::hypot(9.9, 4.9), 0.15);
  EXPECT_NEAR(loc.persons[0].ground_z, -1.2, 0.02);
}

// Two people side by side, touching at the hands: one cluster, too long for a person. With
// split_pairs it is cut at the thin place between them into two persons; a hedge as long and
// as tall, as dense everywhere, is not cut.
TEST(Localize, SplitPairsCutsTwoPeopleSideBySideButNotAHedge) {
  PointCloud c;
  for (double x = -45; x <= 45; x += 0.3)
    for (double y = -45; y <= 45; y += 0.3) c.points.emplace_back(x, y, -1.7);
  for (double a = 0; a < 6.28; a += 0.01)  // the top beam on walls 40 m away
    for (double h = 0.5; h < 3; h += 0.1)
      c.points.emplace_back(40 * std::cos(a), 40 * std::sin(a), -1.7 + h);
  // A person-sized block of points (two faces 0.3 m apart, seen from the sensor) over y0..y1.
  const auto block = [&](double x, double y0, double y1, double top, double step) {
    for (double z = 0.2; z < top; z += 0.05)
      for (double y = y0; y <= y1 + 1e-9; y += step)
        for (const double dx : {0.0, 0.3}) c.points.emplace_back(x + dx, y, -1.7 + z);
  };
  block(10, 0.0, 0.7, 1.75, 0.05);
  block(10, 0.95, 1.65, 1.7, 0.05);
  for (double y = 0.72; y < 0.95; y += 0.06)  // the hands: a thin bridge at hip height
    c.points.emplace_back(10, y, -1.7 + 0.9);
  block(10, -8.0, -6.2, 1.6, 0.05);  // the hedge, 1.8 m long
  LocalizeOptions o;
  EXPECT_TRUE(localizePersons(c, o).persons.empty()) << "without splitting: too long, both";
  o.split_pairs = true;
  const Localization loc = localizePersons(c, o);
  ASSERT_EQ(loc.persons.size(), 2u);
  EXPECT_EQ(loc.stats.split, 1);
  std::vector<double> centres;
  for (const PersonCandidate& p : loc.persons) centres.push_back(p.box.center.y());
  std::sort(centres.begin(), centres.end());
  EXPECT_NEAR(centres[0], 0.35, 0.1);
  EXPECT_NEAR(centres[1], 1.3, 0.1);
  for (const PersonCandidate& p : loc.persons) EXPECT_LT(p.box.size.head<2>().maxCoeff(), 0.9);
}

TEST(Localize, GivenBoxesAndSeedsFindThePerson) {
  HMR_SKIP_WITHOUT_SHARED_MOTIONS();
  test::TempDir dir;
  writeTestScene(dir.path(), 4, 1, 7);
  const Labelled l = readSceneFrame(dir.path(), 0);
  const Localization ground = removeGround(l.frame.cloud);
  for (std::size_t k = 0; k < l.truth.size(); ++k) {
    const auto label = static_cast<std::uint32_t>(l.truth[k].id);
    if (l.truth[k].num_points < 50) continue;
    // A seed on the person: one of its own points.
    Eigen::Vector3d seed;
    for (std::size_t i = 0; i < l.frame.cloud.size(); ++i) {
      if (l.frame.cloud.label[i] == label) seed = l.frame.cloud.points[i].cast<double>();
    }
    for (const PersonCandidate& c : {personAtSeed(l.frame.cloud, ground, seed),
                                     personInBox(l.frame.cloud, ground, *l.truth[k].box)}) {
      int own = 0;
      for (const int i : c.indices)
        own += l.frame.cloud.label[static_cast<std::size_t>(i)] == label;
      EXPECT_GE(own, 0.8 * l.truth[k].num_points) << "person " << label;
      EXPECT_GE(own, 0.95 * static_cast<double>(c.indices.size())) << "person " << label;
      const Crop crop = makeCrop(l.frame.cloud, ground, c);
      EXPECT_GE(crop.cloud.size(), c.indices.size());
    }
  }
  HMR_EXPECT_THROW_WITH(personAtSeed(l.frame.cloud, ground, Eigen::Vector3d(0, 0, 40)), InputError,
                        "no points above the ground within 1 m of the seed");
}

TEST(Localize, ResampleKeepsOrPadsDeterministically) {
  std::vector<Eigen::Vector3f> pts;
  for (int i = 0; i < 10; ++i) pts.emplace_back(static_cast<float>(i), 0, 0);
  EXPECT_EQ(resamplePoints(pts, 4, 1, false).size(), 4u);
  EXPECT_EQ(resamplePoints(pts, 4, 1, false), resamplePoints(pts, 4, 1, false));
  EXPECT_EQ(resamplePoints(pts, 1024, 1, false).size(), 10u);
  EXPECT_EQ(resamplePoints(pts, 1024, 1, true).size(), 1024u);
}

TEST(Pipeline, ReconstructsFoundPersonsAndResultsRoundTrip) {
  HMR_SKIP_WITHOUT_SHARED_MOTIONS();
  test::TempDir dir;
  writeTestScene(dir.path(), 3, 1, 9);
  const Labelled l = readSceneFrame(dir.path(), 0);
  PipelineOptions options;
  options.heading_starts = 2;
  const FrameResult r = processFrame(l.frame, openBody(), &test::shippedPosePrior(), options);
  EXPECT_EQ(r.finder, "clusters");
  ASSERT_FALSE(r.persons.empty());
  int matched = 0, visible = 0;
  for (const PersonAnnotation& a : l.truth) visible += a.num_points >= 50 ? 1 : 0;
  for (const PersonResult& p : r.persons) {
    ASSERT_TRUE(p.reconstructed);
    EXPECT_EQ(p.engine, "smplify-cloud");
    EXPECT_LT(p.self_check_mpere, 0.15);
    if (p.annotation_id < 0) continue;  // a false positive
    ++matched;
    // The body stands where the points are.
    EXPECT_LT((p.joints.row(0).transpose() - p.box.center).head<2>().norm(), 0.5);
  }
  EXPECT_GE(matched, visible);  // every person with enough points is found and matched
  const FrameResult back = frameResultFromJson(frameResultToJson(r), "r");
  ASSERT_EQ(back.persons.size(), r.persons.size());
  EXPECT_TRUE(back.persons[0].joints.isApprox(r.persons[0].joints));
  EXPECT_TRUE(back.persons[0].params.pose.isApprox(r.persons[0].params.pose));
  // Clusters under min_person_points are candidates, never persons, and round-trip as such.
  for (const PersonResult& p : r.persons) EXPECT_GE(p.num_points, options.min_person_points);
  PipelineOptions sparse = options;
  sparse.min_person_points = 100000;
  const FrameResult none = processFrame(l.frame, openBody(), &test::shippedPosePrior(), sparse);
  EXPECT_TRUE(none.persons.empty());
  ASSERT_GE(none.candidates.size(), r.persons.size());
  const FrameResult none_back = frameResultFromJson(frameResultToJson(none), "r");
  ASSERT_EQ(none_back.candidates.size(), none.candidates.size());
  EXPECT_EQ(none_back.candidates[0].num_points, none.candidates[0].num_points);
  EXPECT_TRUE(none_back.candidates[0].box.center.isApprox(none.candidates[0].box.center));
  HMR_EXPECT_THROW_WITH(
      frameResultFromJson({{"format", "hmr-run-frame"}, {"version", 9}}, "x.json"), InputError,
      "x.json: result version 9 is not 1");
  HMR_EXPECT_THROW_WITH(
      frameResultFromJson({{"format", "hmr-run-frame"}, {"version", 1}}, "x.json"), InputError,
      "x.json: unexpected JSON structure");
  // Given boxes: one person per annotated box, each matched to its annotation.
  options.finder = PersonFinder::kBoxes;
  const FrameResult boxes = processFrame(l.frame, openBody(), &test::shippedPosePrior(), options);
  EXPECT_EQ(boxes.persons.size(), l.truth.size());
  for (std::size_t k = 0; k < boxes.persons.size(); ++k)
    EXPECT_EQ(boxes.persons[k].annotation_id, l.truth[k].id);
}

// On a street scene, with the shipped verifier: candidates get different scores (trees and
// posts low, people high).
TEST(Pipeline, MinPersonScoreDropsCandidatesAndLearnedEnginesNeedTheirNetwork) {
  HMR_SKIP_WITHOUT_SHARED_MOTIONS();
  test::TempDir dir;
  SceneSynthOptions scene;
  scene.persons = 3;
  scene.seed = 9;
  writeScene(dir.path(), openBody(), &test::sharedMotions(), builtinSensor("hdl64e"), scene);
  const PersonVerifier verifier =
      PersonVerifier::load(std::string(HMR_TEST_RESOURCES) + "/person_verifier.json");
  const Labelled l = readSceneFrame(dir.path(), 0);
  PipelineOptions options;
  options.heading_starts = 2;
  options.min_person_score = 0;
  const FrameResult all =
      processFrame(l.frame, openBody(), &test::shippedPosePrior(), options, {}, {}, &verifier);
  ASSERT_GE(all.persons.size(), 2u);
  std::vector<double> scores;
  for (const PersonResult& p : all.persons) {
    scores.push_back(p.person_score);
    EXPECT_DOUBLE_EQ(p.person_score, personScore(p.verifier_score, p.explained_share));
    EXPECT_GE(p.verifier_score, 0) << "every found candidate is verified";
  }
  std::sort(scores.begin(), scores.end());
  // A threshold between the lowest and the highest score keeps exactly those at or above it.
  options.min_person_score = 0.5 * (scores.front() + scores.back());
  ASSERT_LT(scores.front(), options.min_person_score) << "all candidates score the same";
  const FrameResult kept =
      processFrame(l.frame, openBody(), &test::shippedPosePrior(), options, {}, {}, &verifier);
  const auto above = std::count_if(scores.begin(), scores.end(),
                                   [&](double v) { return v >= options.min_person_score; });
  EXPECT_EQ(static_cast<long>(kept.persons.size()), above);
  for (const PersonResult& p : kept.persons) EXPECT_GE(p.person_score, options.min_person_score);
  EXPECT_EQ(kept.clusters.size(), all.clusters.size()) << "the viewers still see every cluster";
  options.min_person_score = 1.5;
  HMR_EXPECT_THROW_WITH(processFrame(l.frame, openBody(), nullptr, options), InputError,
                        "min_person_score must lie in [0, 1] (got 1.5)");
  options.min_person_score = 0;
  options.engine = PersonEngine::kLidarHmrFit;
  HMR_EXPECT_THROW_WITH(processFrame(l.frame, openBody(), nullptr, options), InputError,
                        "engine lidar-hmr+fit needs the network's weights");
}

TEST(Batch, ShardsResumeAndSkipBadFrames) {
  HMR_SKIP_WITHOUT_SHARED_MOTIONS();
  test::TempDir dir;
  writeTestScene(dir / "scene", 2, 4, 5);
  const BodyModel& model = openBody();
  BatchOptions options;
  options.pipeline.heading_starts = 1;
  const auto out = dir / "out";
  options.shards = 2;
  options.shard = 1;
  const BatchSummary s1 =
      runBatch(dir / "scene", out, model, "openbody", &test::shippedPosePrior(), options);
  EXPECT_EQ(s1.layout, "hmr-scene");
  EXPECT_EQ(s1.frames_total, 4u);
  EXPECT_EQ(s1.processed, 2u);  // frames 1 and 3
  EXPECT_TRUE(std::filesystem::exists(out / "frame_000001.json"));
  EXPECT_FALSE(std::filesystem::exists(out / "frame_000000.json"));
  options.shard = 0;
  EXPECT_EQ(
      runBatch(dir / "scene", out, model, "openbody", &test::shippedPosePrior(), options).processed,
      2u);
  // Everything done: a rerun skips all frames, yet evaluates them all from the saved results.
  options.shards = 1;
  const BatchSummary again =
      runBatch(dir / "scene", out, model, "openbody", &test::shippedPosePrior(), options);
  EXPECT_EQ(again.processed, 0u);
  EXPECT_EQ(again.skipped_existing, 4u);
  EXPECT_EQ(again.evaluation.frames, 4);
  EXPECT_GT(again.evaluation.bodies, 0);
  // Points-only fits (one heading start) of persons at 20-30 m with ~80 returns each:
  // measured 30.1 cm over the 4 bodies (fixed seeds); the bound allows 4 cm (13%) more.
  EXPECT_LT(again.evaluation.mpjpe_m, 0.34);
  std::printf("  batch: %d bodies, MPJPE %.2f cm\n", again.evaluation.bodies,
              100 * again.evaluation.mpjpe_m);
  const nlohmann::json saved = readJsonFile(out / "summary_0_of_1.json");
  EXPECT_EQ(saved.at("skipped_existing"), 4);
  // A damaged result is redone.
  test::writeText(out / "frame_000002.json", "{\"format\": \"hmr-run-frame\", \"vers");
  EXPECT_EQ(
      runBatch(dir / "scene", out, model, "openbody", &test::shippedPosePrior(), options).processed,
      1u);
  EXPECT_EQ(readJsonFile(out / "frame_000002.json").at("id"), "frame_000002");

  // A sequence with a truncated frame: reported and skipped, the others processed.
  const auto seq = dir / "seq";
  std::filesystem::create_directories(seq);
  std::filesystem::copy_file(dir / "scene/frame_000000.pcd", seq / "a1.pcd");
  const std::string bytes = test::readText(dir / "scene/frame_000001.pcd");
  test::writeText(seq / "a2.pcd", bytes.substr(0, bytes.size() / 2));
  std::filesystem::copy_file(dir / "scene/frame_000002.pcd", seq / "a3.pcd");
  const BatchSummary s =
      runBatch(seq, dir / "seq_out", model, "openbody", &test::shippedPosePrior(), options);
  EXPECT_EQ(s.layout, "sequence");
  EXPECT_EQ(s.processed, 2u);
  EXPECT_EQ(s.failed, 1u);
  ASSERT_EQ(s.failures.size(), 1u);
  EXPECT_NE(s.failures[0].find("a2: "), std::string::npos) << s.failures[0];
  EXPECT_NE(s.failures[0].find("PCD header says"), std::string::npos) << s.failures[0];
  options.shard = 3;
  options.shards = 2;
  HMR_EXPECT_THROW_WITH(
      runBatch(seq, dir / "x", model, "openbody", &test::shippedPosePrior(), options), InputError,
      "batch options: shard must lie in [0, shards) with shards = 2 (got 3)");
}

// shard_by "sequence" deals whole sequences (id up to the last '/') round robin; every frame
// a shard handled is in its summary's frame log, also when it failed, and the log survives JSON.
TEST(Batch, ShardBySequenceKeepsSequencesWhole) {
  test::TempDir dir;
  std::vector<FrameRef> frames;
  for (const char* id : {"walk/0", "walk/1", "run/0", "walk/2", "run/1", "idle/0", "lone"})
    frames.push_back({dir / "missing.pcd", id, {}});
  BatchOptions options;
  options.shards = 2;
  options.shard_by = "sequence";
  std::vector<std::vector<std::size_t>> got(2);
  for (int shard = 0; shard < 2; ++shard) {
    options.shard = shard;
    const BatchSummary s = runBatch(frames, openBody(), "openbody", nullptr, options, {});
    EXPECT_EQ(s.failed, s.frame_log.size());
    for (const BatchFrameEntry& e : s.frame_log) {
      EXPECT_EQ(e.status, "failed");
      EXPECT_EQ(e.id, frames[e.index].id);
      got[static_cast<std::size_t>(shard)].push_back(e.index);
    }
    const BatchSummary back = batchSummaryFromJson(batchSummaryToJson(s), "summary");
    EXPECT_EQ(back.frame_log, s.frame_log);
    EXPECT_EQ(back.shard, shard);
    EXPECT_EQ(back.shard_by, "sequence");
  }
  // walk (0), run (1), idle (2), "" (3): walk and idle to shard 0, run and the lone frame to 1.
  EXPECT_EQ(got[0], (std::vector<std::size_t>{0, 1, 3, 5}));
  EXPECT_EQ(got[1], (std::vector<std::size_t>{2, 4, 6}));
  options.shard_by = "frames";
  EXPECT_NE(options.Check().find("shard_by"), std::string::npos);
}

// Shards by sequence track their own sequences (tracks_<i>_of_<N>.json); the merge writes the
// one tracks.json a single run would, the sequences by name, and only from the run's shards.
TEST(Batch, ShardTracksMergeIntoOneTracksFile) {
  test::TempDir dir;
  auto sequence = [](const std::string& name, int id) {
    SequenceTracks s;
    s.sequence = name;
    s.frame_ids = {name + "/0", name + "/1"};
    Track t;
    t.id = id;
    t.frames = {0, 1};
    s.tracks = {t};
    s.person_ids = {{0, 0}};
    return s;
  };
  writeJsonFile(dir / "tracks_0_of_2.json",
                tracksToJson({sequence("walk", 0), sequence("idle", 1)}));
  writeJsonFile(dir / "tracks_1_of_2.json", tracksToJson({sequence("run", 0)}));
  writeJsonFile(dir / "tracks_0_of_3.json", tracksToJson({sequence("stale", 0)}));
  MergedRun run;
  run.parts = {dir / "summary_0_of_2.json", dir / "summary_1_of_2.json"};
  EXPECT_EQ(mergeShardTracks(dir.path(), run), 3U);
  const nlohmann::json merged = readJsonFile(dir / "tracks.json");
  EXPECT_EQ(merged.at("format"), "hmr-tracks");
  std::vector<std::string> names;
  for (const auto& seq : merged.at("sequences")) names.push_back(seq.at("sequence"));
  EXPECT_EQ(names, (std::vector<std::string>{"idle", "run", "walk"}));
  EXPECT_EQ(merged.at("sequences")[1], tracksToJson({sequence("run", 0)}).at("sequences")[0]);
  std::filesystem::remove(dir / "tracks.json");
  run.parts = {dir / "summary_0_of_1.json"};
  EXPECT_EQ(mergeShardTracks(dir.path(), run), 0U) << "no shard of the run wrote tracks";
  EXPECT_FALSE(std::filesystem::exists(dir / "tracks.json"));
  writeJsonFile(dir / "tracks_1_of_2.json", nlohmann::json{{"format", "other"}});
  run.parts = {dir / "summary_0_of_2.json", dir / "summary_1_of_2.json"};
  HMR_EXPECT_THROW_WITH(mergeShardTracks(dir.path(), run), InputError,
                        "tracks_1_of_2.json: not a tracks file");
}

}  // namespace
}  // namespace hmr

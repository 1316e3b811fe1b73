// The engine as an application calls it: per-person reconstruction, in-memory batches,
// progress and cancel for fits, frames, batches and dataset generation, and errors from
// worker threads that reach the caller instead of ending the process.
#include <gtest/gtest.h>

#include <atomic>
#include <nlohmann/json.hpp>

#include "builtin_readers_env.h"
#include "hmr/body/rotation.h"
#include "hmr/core/error.h"
#include "hmr/io/json_file.h"
#include "hmr/metrics/metrics.h"
#include "hmr/scene/batch.h"
#include "hmr/sim/synth.h"
#include "hmr/solve/mesh_ik.h"
#include "shared_assets.h"
#include "test_util.h"

namespace hmr {
namespace {

using test::openBody;

std::filesystem::path sceneOf(const test::TempDir& dir, int persons, int frames,
                              std::uint64_t seed) {
  SceneSynthOptions o;
  o.persons = persons;
  o.frames = frames;
  o.seed = seed;
  o.clutter = SceneClutter::kBoxes;  // the scenes these figures were measured on
  const auto scene = dir / "scene";
  writeScene(scene, openBody(), &test::sharedMotions(), builtinSensor("hdl64e"), o);
  return scene;
}

Frame readFrame(const FrameRef& ref) {
  Frame f = ReaderRegistry::global().read(ref.cloud);
  if (ref.annotate) ref.annotate(f);
  return f;
}

std::vector<Eigen::Vector3f> pointsOfLabel(const PointCloud& cloud, std::uint32_t label) {
  std::vector<Eigen::Vector3f> points;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    if (cloud.label[i] == label) points.push_back(cloud.points[i]);
  }
  return points;
}

TEST(EngineApi, ReconstructPersonGivesTheBodyOfTheFramePipeline) {
  HMR_SKIP_WITHOUT_SHARED_MOTIONS();
  test::TempDir dir;
  const auto frames = enumerateFrames(sceneOf(dir, 3, 1, 9));
  const Frame frame = readFrame(frames.at(0));
  PipelineOptions options;
  options.heading_starts = 2;
  options.min_person_score = 0;  // every candidate, to compare with localizePersons
  Executor one(1);
  const FrameResult r =
      processFrame(frame, openBody(), &test::shippedPosePrior(), options, Control{&one});
  ASSERT_FALSE(r.persons.empty());
  // The viewer's data comes with the result.
  EXPECT_EQ(r.is_ground.size(), frame.cloud.size());
  EXPECT_GE(r.clusters.size(), r.persons.size());
  // The studio's path: the crop made independently, then one person.
  const Localization loc = localizePersons(frame.cloud, options.localize);
  ASSERT_EQ(loc.persons.size(), r.persons.size());
  for (std::size_t k = 0; k < r.persons.size(); ++k) {
    const PersonResult& p = r.persons[k];
    ASSERT_TRUE(p.reconstructed);
    EXPECT_EQ(p.vertices.rows(), openBody().numVertices());
    EXPECT_EQ(p.crop.size(), static_cast<std::size_t>(p.num_points));
    EXPECT_EQ(p.fit.termination == Termination::kConverged ||
                  p.fit.termination == Termination::kNoConvergence,
              true);
    const Crop crop = makeCrop(frame.cloud, loc, loc.persons[k], options.localize);
    const PersonAnnotation* a = nullptr;
    for (const auto& q : frame.persons) {
      if (q.id == p.annotation_id) a = &q;
    }
    const PersonResult one_person =
        reconstructPerson(openBody(), &test::shippedPosePrior(), crop, a, nullptr, options);
    EXPECT_TRUE(one_person.params.pose.isApprox(p.params.pose, 1e-9)) << "person " << k;
    EXPECT_TRUE(one_person.joints.isApprox(p.joints, 1e-9)) << "person " << k;
    EXPECT_DOUBLE_EQ(one_person.person_score, p.person_score);
    // A real person is explained by its body; the share and the score lie in [0, 1].
    if (p.annotation_id >= 0 && p.num_points >= 100) {
      EXPECT_GT(p.explained_share, 0.8);
      EXPECT_GT(p.person_score, 0.9) << "not verified: the fit's evidence alone";
    }
    EXPECT_DOUBLE_EQ(p.person_score, personScore(-1, p.explained_share));
    EXPECT_LE(p.person_score, 1.0);
  }
  // A refit from the result stays where it was.
  const Crop crop = makeCrop(frame.cloud, loc, loc.persons[0], options.localize);
  const PersonResult refit = reconstructPerson(openBody(), &test::shippedPosePrior(), crop, nullptr,
                                               &r.persons[0].params, options);
  EXPECT_LT((refit.joints - r.persons[0].joints).rowwise().norm().maxCoeff(), 0.05);
}

// A body standing upright at `at` (model y up -> z up), facing -x (the sensor), left elbow bent.
BodyParams uprightBody(const Eigen::Vector3d& at) {
  BodyParams p;
  p.betas = Eigen::VectorXd::Zero(openBody().numBetas());
  Eigen::Matrix3d upright;
  upright << 0, 0, -1, -1, 0, 0, 0, 1, 0;
  p.pose.row(0) = matrixToAxisAngle(upright).transpose();
  p.pose.row(18) << 0, 0.9, 0;
  p.transl = at;
  return p;
}

// A person with fewer points than min_points gets no body, unless keypoints place it (the
// studio's refit of a far person whose joints the user set; a dataset's keypoints).
TEST(EngineApi, TooFewPointsGiveNoBodyUnlessKeypointsPlaceIt) {
  const BodyParams truth = uprightBody({25, 3, 1});
  const BodyOutput body = openBody().forward(truth);
  Crop crop;
  for (const int v : {10, 1500, 3000, 5000})  // 4 returns
    crop.cloud.points.push_back(body.vertices.row(v).transpose().cast<float>());
  crop.box.center = body.joints.row(0).transpose();
  crop.box.size << 0.8, 0.8, 1.8;
  crop.distance = crop.box.center.head<2>().norm();
  PipelineOptions options;
  options.heading_starts = 1;
  ASSERT_LT(4, options.min_points);
  const PersonResult none =
      reconstructPerson(openBody(), &test::shippedPosePrior(), crop, nullptr, nullptr, options);
  EXPECT_FALSE(none.reconstructed);
  EXPECT_EQ(none.engine, "none (too few points)");
  EXPECT_EQ(none.num_points, 4);
  EXPECT_EQ(none.vertices.rows(), 0);
  PersonAnnotation a;
  a.keypoints.positions = body.joints;
  a.keypoints.weight.fill(1.0);
  const BodyParams* const starts[] = {nullptr, &truth};
  for (const BodyParams* init : starts) {
    const PersonResult placed =
        reconstructPerson(openBody(), &test::shippedPosePrior(), crop, &a, init, options);
    ASSERT_TRUE(placed.reconstructed) << placed.engine;
    EXPECT_LT(mpjpe(placed.joints, body.joints), 0.03)
        << "the body follows the keypoints, from " << (init ? "the truth" : "a cold start");
  }
  // Without keypoints (--no-keypoints) the annotation's keypoints are not used.
  options.use_keypoints = false;
  EXPECT_FALSE(reconstructPerson(openBody(), &test::shippedPosePrior(), crop, &a, nullptr, options)
                   .reconstructed);
}

// A segmented single-person frame (the lidarhuman26m and sloper4d layouts): the whole cloud is
// the person, matched to the frame's one annotation; the dataset's keypoints drive the fit unless
// use_keypoints is off (hmr run --no-keypoints).
TEST(EngineApi, SegmentedPersonFramesAndDatasetKeypoints) {
  const BodyParams truth = uprightBody({7, -2, 1});
  const BodyOutput body = openBody().forward(truth);
  Frame frame;
  frame.single_person = true;
  const Eigen::Vector3d centre = body.joints.row(0).transpose();
  for (Eigen::Index v = 0; v < body.vertices.rows(); v += 4) {  // the side facing the sensor
    const Eigen::Vector3d x = body.vertices.row(v).transpose();
    if ((x - centre).head<2>().dot(centre.head<2>()) < 0)
      frame.cloud.points.push_back(x.cast<float>());
  }
  PersonAnnotation a;
  a.id = 7;
  a.params = truth;
  frame.persons.push_back(a);
  PipelineOptions options;
  const FrameResult points_only =
      processFrame(frame, openBody(), &test::shippedPosePrior(), options);
  EXPECT_EQ(points_only.finder, "segmented");
  ASSERT_EQ(points_only.persons.size(), 1u);
  const PersonResult& p = points_only.persons[0];
  ASSERT_TRUE(p.reconstructed) << p.engine;
  EXPECT_EQ(p.annotation_id, 7);
  EXPECT_EQ(static_cast<std::size_t>(p.num_points), frame.cloud.size());
  // Points alone (the side facing the sensor, noise-free): 23.7 cm measured, as Smplify-Cloud's
  // points-only fits go (README; a front/back flip would give about 50); keypoints below.
  EXPECT_LT(mpjpe(p.joints, body.joints), 0.30);
  // The dataset's keypoints (2 cm off every joint) pull the body onto the truth.
  for (int j = 0; j < kNumJoints; ++j) {
    frame.persons[0].keypoints.positions.row(j) =
        body.joints.row(j) + Eigen::RowVector3d(0.02, -0.02, 0.01) * std::cos(j);
    frame.persons[0].keypoints.weight[static_cast<std::size_t>(j)] = 1.0;
  }
  const FrameResult guided = processFrame(frame, openBody(), &test::shippedPosePrior(), options);
  ASSERT_TRUE(guided.persons.at(0).reconstructed);
  EXPECT_LT(mpjpe(guided.persons[0].joints, body.joints), 0.035);
  EXPECT_LT(mpjpe(guided.persons[0].joints, body.joints), mpjpe(p.joints, body.joints));
  options.use_keypoints = false;
  const FrameResult ignored = processFrame(frame, openBody(), &test::shippedPosePrior(), options);
  EXPECT_TRUE(ignored.persons.at(0).params.pose.isApprox(p.params.pose, 1e-12))
      << "use_keypoints off fits the points alone";
}

TEST(EngineApi, InMemoryBatchWritesNoFilesAndReportsEveryFrame) {
  HMR_SKIP_WITHOUT_SHARED_MOTIONS();
  test::TempDir dir;
  const auto scene = sceneOf(dir, 2, 3, 5);
  const auto before = std::distance(std::filesystem::directory_iterator(scene), {});
  BatchOptions options;
  options.pipeline.heading_starts = 1;
  std::vector<std::string> seen;
  std::vector<Progress> progress;
  const BatchSummary s = runBatch(
      enumerateFrames(scene), openBody(), "openbody", &test::shippedPosePrior(), options,
      [&](const FrameOutcome& o) {
        seen.push_back(o.ref.id);
        ASSERT_NE(o.frame, nullptr);
        EXPECT_EQ(o.result.points, o.frame->cloud.size());
        EXPECT_EQ(o.truth.size(), 2u);
      },
      Control{nullptr, nullptr, [&](const Progress& p) {
                progress.push_back(p);
                return true;
              }});
  EXPECT_EQ(seen, (std::vector<std::string>{"frame_000000", "frame_000001", "frame_000002"}));
  EXPECT_EQ(s.processed, 3u);
  EXPECT_EQ(s.termination, Termination::kConverged);
  EXPECT_GT(s.evaluation.frames, 0);
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(scene), {}), before);
  ASSERT_FALSE(progress.empty());
  EXPECT_EQ(progress.back().done, 3u);
  EXPECT_EQ(progress.back().total, 3u);
}

TEST(EngineApi, CancelEndsAFitWithCancelledAndItsParameters) {
  HMR_SKIP_WITHOUT_SHARED_MOTIONS();
  test::TempDir dir;
  const Frame frame = readFrame(enumerateFrames(sceneOf(dir, 1, 1, 9)).at(0));
  const std::vector<Eigen::Vector3f> points = pointsOfLabel(frame.cloud, 1);
  ASSERT_GT(points.size(), 50u);
  FitOptions options;
  options.rounds = 6;
  // Stop when the second round starts: the first round's result comes back.
  int rounds_seen = 0;
  const Control stop_at_second{nullptr, nullptr, [&](const Progress& p) {
                                 ++rounds_seen;
                                 return p.done < 1;
                               }};
  const FitResult r = fitBody(openBody(), &test::shippedPosePrior(), KeypointSet{}, points, options,
                              nullptr, stop_at_second);
  EXPECT_EQ(r.summary.termination, Termination::kCancelled);
  EXPECT_FALSE(r.summary.converged());
  EXPECT_EQ(rounds_seen, 2);
  EXPECT_GT(r.summary.iterations, 0);
  EXPECT_LT(r.summary.final_cost, r.summary.initial_cost);
  // A token cancelled before the start: nothing is solved, nothing is thrown.
  CancelToken token;
  token.cancel();
  const FitResult none = fitBody(openBody(), &test::shippedPosePrior(), KeypointSet{}, points,
                                 options, nullptr, Control{nullptr, &token});
  EXPECT_EQ(none.summary.termination, Termination::kCancelled);
  EXPECT_EQ(none.summary.iterations, 0);
  // A token cancelled from another thread while Ceres iterates.
  CancelToken late;
  std::thread canceller([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(30));
    late.cancel();
  });
  options.rounds = 200;
  const FitResult later = fitBody(openBody(), &test::shippedPosePrior(), KeypointSet{}, points,
                                  options, nullptr, Control{nullptr, &late});
  canceller.join();
  EXPECT_EQ(later.summary.termination, Termination::kCancelled);
  const nlohmann::json j = fitSummaryToJson(later.summary);
  EXPECT_EQ(j["termination"], "cancelled");
  EXPECT_EQ(fitSummaryFromJson(j, "s").termination, Termination::kCancelled);
}

TEST(EngineApi, CancelEndsAFrameAndABatchWithAWrittenSummary) {
  HMR_SKIP_WITHOUT_SHARED_MOTIONS();
  test::TempDir dir;
  const auto scene = sceneOf(dir, 6, 3, 12);
  const Frame frame = readFrame(enumerateFrames(scene).at(0));
  PipelineOptions options;
  options.heading_starts = 1;
  Executor one(1);
  // Frame: stop after the first person.
  const FrameResult r =
      processFrame(frame, openBody(), &test::shippedPosePrior(), options,
                   Control{&one, nullptr, [](const Progress& p) { return p.done < 1; }});
  ASSERT_GE(r.persons.size(), 2u);
  EXPECT_EQ(r.termination, Termination::kCancelled);
  EXPECT_TRUE(r.persons[0].reconstructed);
  EXPECT_FALSE(r.persons.back().reconstructed);
  EXPECT_EQ(r.persons.back().engine, "none (cancelled)");
  EXPECT_EQ(frameResultFromJson(frameResultToJson(r), "r").termination, Termination::kCancelled);
  // Batch: the token is cancelled once the first frame is done.
  BatchOptions batch;
  batch.pipeline = options;
  CancelToken token;
  const auto out = dir / "out";
  const BatchSummary s = runBatch(scene, out, openBody(), "openbody", &test::shippedPosePrior(),
                                  batch, Control{&one, &token, [&](const Progress& p) {
                                                   if (p.done >= 1) token.cancel();
                                                   return true;
                                                 }});
  EXPECT_EQ(s.termination, Termination::kCancelled);
  EXPECT_EQ(s.processed, 1u);
  EXPECT_TRUE(std::filesystem::exists(out / "frame_000000.json"));
  EXPECT_FALSE(std::filesystem::exists(out / "frame_000001.json"));
  const nlohmann::json summary = readJsonFile(out / "summary_0_of_1.json");
  EXPECT_EQ(summary["termination"], "cancelled");
  EXPECT_EQ(summary["processed"], 1);
  // The next run finishes what is missing.
  const BatchSummary rest =
      runBatch(scene, out, openBody(), "openbody", &test::shippedPosePrior(), batch);
  EXPECT_EQ(rest.termination, Termination::kConverged);
  EXPECT_EQ(rest.processed, 2u);
  EXPECT_EQ(rest.skipped_existing, 1u);
}

TEST(EngineApi, CancelledGenerationLeavesACompleteSmallerDataset) {
  HMR_SKIP_WITHOUT_SHARED_MOTIONS();
  test::TempDir dir;
  const MotionLibrary& motions = test::sharedMotions();
  const PoseSampler sampler(&motions, openBody().numBetas());
  PersonDatasetOptions o;
  o.count = 400;
  const DatasetSummary s =
      writePersonDataset(dir / "persons", openBody(), sampler, builtinSensor("hdl64e"), o,
                         Control{nullptr, nullptr, [](const Progress& p) { return p.done < 64; }});
  EXPECT_EQ(s.termination, Termination::kCancelled);
  EXPECT_EQ(s.train + s.val, 64);
  const PersonDataset d = PersonDataset::open(dir / "persons");
  EXPECT_EQ(d.size("train") + d.size("val"), 64u);
}

TEST(EngineApi, WorkerErrorsReachTheCaller) {
  HMR_SKIP_WITHOUT_SHARED_MOTIONS();
  // A person whose keypoints hold NaN: the fit throws inside a pool worker.
  test::TempDir dir;
  Frame frame = readFrame(enumerateFrames(sceneOf(dir, 1, 1, 9)).at(0));
  frame.single_person = true;
  PersonAnnotation bad;
  for (int k = 0; k < kNumJoints; ++k) bad.keypoints.weight[static_cast<std::size_t>(k)] = 1;
  bad.keypoints.positions(3, 1) = std::numeric_limits<double>::quiet_NaN();
  frame.persons = {bad};
  Executor pool(2);
  HMR_EXPECT_THROW_WITH(
      processFrame(frame, openBody(), &test::shippedPosePrior(), PipelineOptions{}, Control{&pool}),
      InputError, "non-finite");
  // MeshIK's batch: a mesh of the wrong size among good ones.
  const MeshIk ik(openBody());
  std::vector<Points3> meshes(6, openBody().forward(BodyParams{}).vertices);
  meshes[4] = Points3::Zero(10, 3);
  HMR_EXPECT_THROW_WITH(ik.solve(meshes, &pool), InputError, "vertices");
}

TEST(EngineApi, BoxFinderOnAFrameWithoutBoxesFindsNobody) {
  HMR_SKIP_WITHOUT_SHARED_MOTIONS();
  test::TempDir dir;
  Frame frame = readFrame(enumerateFrames(sceneOf(dir, 2, 1, 9)).at(0));
  frame.persons.clear();  // a KITTI frame whose labels hold no pedestrian
  PipelineOptions options;
  options.finder = PersonFinder::kBoxes;
  const FrameResult r = processFrame(frame, openBody(), &test::shippedPosePrior(), options);
  EXPECT_TRUE(r.persons.empty());
  EXPECT_EQ(r.termination, Termination::kConverged);
  EXPECT_EQ(r.finder, "boxes");
}

TEST(EngineApi, ColdStartTriesHeadingsAndKeepsTheBest) {
  HMR_SKIP_WITHOUT_SHARED_MOTIONS();
  test::TempDir dir;
  const Frame frame = readFrame(enumerateFrames(sceneOf(dir, 1, 1, 9)).at(0));
  const std::vector<Eigen::Vector3f> points = pointsOfLabel(frame.cloud, 1);
  FitOptions options;
  const FitResult one =
      fitFromColdStart(openBody(), &test::shippedPosePrior(), {}, points, options, 1);
  const FitResult four =
      fitFromColdStart(openBody(), &test::shippedPosePrior(), {}, points, options, 4);
  EXPECT_LE(four.summary.final_cost, one.summary.final_cost);
  HMR_EXPECT_THROW_WITH(
      fitFromColdStart(openBody(), &test::shippedPosePrior(), {}, points, options, 0), InputError,
      "heading starts 0 must lie in [1, 16]");
}

TEST(EngineApi, ResultsAreInTheFilesOwnCoordinates) {
  HMR_SKIP_WITHOUT_SHARED_MOTIONS();
  // The same scene, georeferenced: points relative to an origin near 637 km.
  test::TempDir dir;
  Frame frame = readFrame(enumerateFrames(sceneOf(dir, 2, 1, 9)).at(0));
  PipelineOptions options;
  options.heading_starts = 1;
  const FrameResult local = processFrame(frame, openBody(), &test::shippedPosePrior(), options);
  const Eigen::Vector3d origin(637177.98, 849394.25, 411.5);
  frame.cloud.origin = origin;
  const FrameResult geo = processFrame(frame, openBody(), &test::shippedPosePrior(), options);
  ASSERT_FALSE(geo.persons.empty());
  EXPECT_EQ(geo.origin, origin);
  const nlohmann::json j = frameResultToJson(geo);
  EXPECT_EQ(j["origin"][0].get<double>(), origin.x());
  const auto& p = j["persons"][0];
  // Box centre, joints and transl in file coordinates, exact to the metre's fraction.
  EXPECT_NEAR(p["box"]["center"][0].get<double>(), origin.x() + local.persons[0].box.center.x(),
              1e-6);
  EXPECT_NEAR(p["joints"][0][1].get<double>(), origin.y() + local.persons[0].joints(0, 1), 1e-6);
  EXPECT_NEAR(p["transl"][2].get<double>(), origin.z() + local.persons[0].params.transl.z(), 1e-6);
  // Reading subtracts the origin again.
  const FrameResult back = frameResultFromJson(j, "geo.json");
  EXPECT_EQ(back.origin, origin);
  EXPECT_LT((back.persons[0].joints - local.persons[0].joints).cwiseAbs().maxCoeff(), 1e-6);
  // Seeds are given in file coordinates too.
  options.finder = PersonFinder::kSeeds;
  options.seeds = {origin + local.persons[0].box.center};
  const FrameResult seeded = processFrame(frame, openBody(), &test::shippedPosePrior(), options);
  ASSERT_EQ(seeded.persons.size(), 1u);
  EXPECT_LT((seeded.persons[0].box.center - local.persons[0].box.center).head<2>().norm(), 0.3);
}

TEST(EngineApi, MeshIkOwnsItsModel) {
  std::optional<MeshIk> ik;
  {
    const BodyModel reloaded = openBody();  // a model that goes away, as on a reload
    ik.emplace(reloaded);
  }
  BodyParams p;
  p.pose(18, 1) = -1.0;
  const Points3 mesh = openBody().forward(p).vertices;
  EXPECT_LT(ik->solve(mesh).rms_error_m, 1e-3);
}

}  // namespace
}  // namespace hmr

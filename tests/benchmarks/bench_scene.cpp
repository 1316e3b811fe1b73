// Scene benchmarks. Targets: localising the people in a 64-beam frame (HDL-64E, ground
// removal + clustering + filtering) in at most 100 ms; localisation plus verification of the
// candidates (hmr/scene/verify.h) of a 64-beam street frame in at most 150 ms; the track stage
// (hmr/scene/track.h) with --temporal on a 50-frame sequence of 10 people at 10 frames/s or more.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <random>

#include "bench_motions.h"
#include "hmr/body/model_npz.h"
#include "hmr/body/rotation.h"
#include "hmr/io/point_cloud.h"
#include "hmr/scene/localize.h"
#include "hmr/scene/pipeline.h"
#include "hmr/scene/track.h"
#include "hmr/scene/verify.h"
#include "hmr/sim/synth.h"

namespace {

// A generated HDL-64E frame with 8 persons (written once to a temporary folder).
hmr::PointCloud makeFrame(hmr::SceneClutter clutter) {
  const auto dir = std::filesystem::temp_directory_path() / "hmr_bench_scene";
  const hmr::BodyModel model = hmr::loadBodyModel(HMR_TEST_MODEL);
  const hmr::MotionLibrary lib = hmr::bench::sharedMotionsOrNone(model);
  hmr::SceneSynthOptions options;
  options.persons = 8;
  options.seed = 3;
  options.clutter = clutter;
  hmr::writeScene(dir, model, &lib, hmr::builtinSensor("hdl64e"), options);
  hmr::PointCloud c = hmr::readPcd(dir / "frame_000000.pcd");
  std::filesystem::remove_all(dir);
  return c;
}
// The boxes scene the 100 ms target was measured on, and a street.
const hmr::PointCloud& frame() {
  static const hmr::PointCloud cloud = makeFrame(hmr::SceneClutter::kBoxes);
  return cloud;
}
const hmr::PointCloud& streetFrame() {
  static const hmr::PointCloud cloud = makeFrame(hmr::SceneClutter::kStreet);
  return cloud;
}

void BM_GroundRemoval(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(hmr::removeGround(frame()).stats.ground_points);
  state.counters["points"] = static_cast<double>(frame().size());
}
BENCHMARK(BM_GroundRemoval)->Unit(benchmark::kMillisecond);

void BM_LocalizeFrame(benchmark::State& state) {
  hmr::LocalizeStats stats;
  for (auto _ : state) {
    const hmr::Localization loc = hmr::localizePersons(frame());
    stats = loc.stats;
    benchmark::DoNotOptimize(loc.persons.size());
  }
  state.counters["points"] = static_cast<double>(frame().size());
  state.counters["ground_ms"] = stats.ground_ms;
  state.counters["cluster_ms"] = stats.cluster_ms;
  state.counters["clusters"] = stats.clusters;
}
BENCHMARK(BM_LocalizeFrame)->Unit(benchmark::kMillisecond);

void BM_LocalizeAndVerifyStreetFrame(benchmark::State& state) {
  const hmr::PersonVerifier verifier =
      hmr::PersonVerifier::load(std::string(HMR_TEST_RESOURCES) + "/person_verifier.json");
  std::size_t candidates = 0, kept = 0;
  for (auto _ : state) {
    hmr::Localization loc = hmr::localizePersons(streetFrame());
    hmr::scoreCandidates(streetFrame(), verifier, loc);
    candidates = loc.persons.size();
    kept = static_cast<std::size_t>(
        std::count_if(loc.persons.begin(), loc.persons.end(), [](const hmr::PersonCandidate& c) {
          return c.verifier_score >= hmr::kDefaultMinPersonScore;
        }));
    benchmark::DoNotOptimize(kept);
  }
  state.counters["points"] = static_cast<double>(streetFrame().size());
  state.counters["candidates"] = static_cast<double>(candidates);
  state.counters["verified"] = static_cast<double>(kept);
}
BENCHMARK(BM_LocalizeAndVerifyStreetFrame)->Unit(benchmark::kMillisecond);

// A 50-frame sequence of 10 people walking (random poses with per-frame noise), through the
// track stage: linking, and --temporal with and without the pose smoothing. Target: 10 frames/s
// (issue: a 10-person sequence at 10 frames/s or more).
std::vector<hmr::FrameResult> walkingSequence(const hmr::BodyModel& model) {
  std::mt19937_64 rng(11);
  std::normal_distribution<double> n(0, 1);
  std::vector<hmr::FrameResult> frames(50);
  for (int k = 0; k < 10; ++k) {
    const double heading = 0.6 * k, x0 = 3 + 2.5 * k, y0 = -10 + 2 * k;
    hmr::BodyParams base;
    for (int j = 1; j < hmr::kNumJoints; ++j)
      for (int c = 0; c < 3; ++c) base.pose(j, c) = 0.2 * n(rng);
    base.pose.row(0) = hmr::matrixToAxisAngle(hmr::worldFromModelRotation(heading)).transpose();
    for (int f = 0; f < 50; ++f) {
      hmr::PersonResult p;
      p.id = k + 1;
      p.reconstructed = true;
      p.num_points = 150;
      p.person_score = 0.9;
      p.params = base;
      for (int j = 1; j < hmr::kNumJoints; ++j)
        for (int c = 0; c < 3; ++c) p.params.pose(j, c) += 0.05 * n(rng);
      const double t = 0.1 * f;
      p.params.transl =
          Eigen::Vector3d(x0 + 1.3 * t * std::cos(heading), y0 + 1.3 * t * std::sin(heading), 1);
      p.box.center = p.params.transl;
      p.box.size = Eigen::Vector3d(0.6, 0.5, 1.7);
      p.joints = model.forward(p.params).joints;
      frames[static_cast<std::size_t>(f)].persons.push_back(p);
    }
  }
  return frames;
}

// temporal: as hmr run --temporal (the default pose smoothing); pose_smoothing 0: the
// turn-round only.
void trackStage(benchmark::State& state, bool temporal, double pose_smoothing) {
  const hmr::BodyModel model = hmr::loadBodyModel(HMR_TEST_MODEL);
  const std::vector<hmr::FrameResult> sequence = walkingSequence(model);
  hmr::TrackOptions o;
  o.temporal = temporal;
  o.pose_smoothing = pose_smoothing;
  for (auto _ : state) {
    std::vector<hmr::FrameResult> frames = sequence;
    benchmark::DoNotOptimize(hmr::trackSequence(frames, model, o));
  }
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(sequence.size()));
}
void BM_TrackLinkOnly(benchmark::State& s) {
  trackStage(s, false, 0);
}
void BM_TrackTemporal(benchmark::State& s) {
  trackStage(s, true, hmr::TrackOptions().pose_smoothing);
}
void BM_TrackTemporalTurnRoundOnly(benchmark::State& s) {
  trackStage(s, true, 0);
}
// The whole stage as hmr run --temporal runs it on a sequence's points: the smoothing, then
// each body fitted to its person's points (here ~280 points of the walker's noise-free body a
// person, as at 10-15 m), on the benchmark's pool (HMR threads: all cores).
void BM_TrackTemporalWithPoints(benchmark::State& state) {
  const hmr::BodyModel model = hmr::loadBodyModel(HMR_TEST_MODEL);
  const hmr::PosePrior prior =
      hmr::PosePrior::load(std::string(HMR_TEST_RESOURCES) + "/pose_prior.npz");
  const std::vector<hmr::FrameResult> sequence = walkingSequence(model);
  hmr::TrackPoints points;
  points.prior = &prior;
  for (const hmr::FrameResult& f : sequence) {
    points.points.emplace_back();
    for (const hmr::PersonResult& p : f.persons) {
      hmr::BodyParams clean = sequence.front().persons[points.points.back().size()].params;
      clean.transl = p.params.transl;
      const hmr::Points3 v = model.forward(clean).vertices;
      std::vector<Eigen::Vector3f>& crop = points.points.back().emplace_back();
      for (Eigen::Index i = 0; i < v.rows(); i += 25)
        crop.push_back(v.row(i).transpose().cast<float>());
    }
  }
  hmr::TrackOptions link, o;
  link.temporal = false;
  o.temporal = true;
  for (auto _ : state) {
    std::vector<hmr::FrameResult> frames = sequence;
    const std::vector<hmr::Track> tracks = hmr::trackSequence(frames, model, link);
    hmr::refineTemporal(frames, tracks, model, o, &points);
    benchmark::DoNotOptimize(frames);
  }
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(sequence.size()));
}
BENCHMARK(BM_TrackLinkOnly)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_TrackTemporal)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_TrackTemporalWithPoints)->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(BM_TrackTemporalTurnRoundOnly)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();

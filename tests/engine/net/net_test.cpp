// The learned engine (engine/net): shapes and masks, training steps, exact resume, MeshIK
// against the solve layer's, and weights for another body model.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <set>
#include <thread>

#include "hmr/body/model_npz.h"
#include "hmr/body/rotation.h"
#include "hmr/core/error.h"
#include "hmr/core/random.h"
#include "hmr/io/json_file.h"
#include "hmr/net/lidar_hmr.h"
#include "hmr/net/trainer.h"
#include "hmr/sim/pose_sampler.h"
#include "hmr/sim/synth.h"
#include "hmr/solve/mesh_ik.h"
#include "test_util.h"

namespace hmr {
namespace {

std::shared_ptr<const BodyModel> openBody() {
  static const auto m = std::make_shared<const BodyModel>(loadBodyModel(HMR_TEST_MODEL));
  return m;
}

// A network small enough for the tests.
NetConfig tinyNet() {
  NetConfig c;
  c.num_points = 128;
  c.point_tokens = 32;
  c.channels = {16, 32};
  c.grid_m = {0.15};
  c.neighbours = 8;
  c.token_dim = 32;
  c.attention_max_vertices = 100;
  c.embed_max_vertices = 200;
  return c;
}

std::filesystem::path tempDir(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("hmr_net_test_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

BodyParams randomBody(std::uint64_t seed) {
  const PoseSampler sampler(nullptr, 10);
  std::mt19937_64 rng(seed);
  BodyParams p = sampler.sample(rng).params;
  p.pose.row(0) << gaussian(rng, 0.5), gaussian(rng, 0.5), gaussian(rng, 0.5);
  p.transl << 8 + gaussian(rng, 1), gaussian(rng, 1), gaussian(rng, 0.2);
  return p;
}

// A crop of `n` points on the body's surface (vertices with 1 cm noise), deterministic.
TrainSample sampleOnBody(std::uint64_t seed, int n = 200) {
  const BodyModel& m = *openBody();
  TrainSample s;
  s.params = randomBody(seed);
  const BodyOutput out = m.forward(s.params);
  s.joints = out.joints;
  s.vertices = out.vertices;
  std::mt19937_64 rng(mixSeed(seed, 7));
  for (int i = 0; i < n; ++i) {
    const auto v = static_cast<Eigen::Index>(rng() % static_cast<std::uint64_t>(m.numVertices()));
    s.points.push_back(
        (out.vertices.row(v).transpose() +
         Eigen::Vector3d(gaussian(rng, 0.01), gaussian(rng, 0.01), gaussian(rng, 0.01)))
            .cast<float>());
  }
  return s;
}

// What ShippedWeightsLoadAndGiveTheRecordedErrors measures with the shipped weights (with the
// shape head and the flip test; 8.32 / 8.06 without the flip test, 8.42 / 8.41 before the head)
// and the joint-guided MeshIK polish (NetConfig::ik_polish_iterations; 12.10 / 12.58 without it,
// before the head).
constexpr double kShippedMpjpeCm = 7.77, kShippedMpvpeCm = 7.71;

PointCloud cloudOf(const TrainSample& s) {
  PointCloud c;
  c.points = s.points;
  return c;
}

// Debian's Ceres target links ATLAS's libf77blas, which once came first and took libtorch's
// sgemm (the network 2.4x slower at batch 1, see engine/CMakeLists.txt). The BLAS must be the
// libblas.so.3 that the system's alternatives select (OpenBLAS after scripts/setup.sh).
TEST(Net, SgemmIsTheSelectedBlas) {
  const std::string lib = LidarHmrNet::blasLibrary();
  EXPECT_EQ(std::filesystem::path(lib.substr(0, lib.find(' '))).filename(), "libblas.so.3") << lib;
}

TEST(Net, ShapesAndMasksForASmallCrop) {
  const LidarHmrNet net(openBody(), tinyNet(), 3);
  const TrainSample s = sampleOnBody(1, 50);  // fewer points than num_points (128)
  const NetResult r = net.infer(cloudOf(s));
  const MeshHierarchy& h = openBody()->data().hierarchy;
  ASSERT_EQ(r.levels.size(), static_cast<std::size_t>(h.numLevels()));
  for (int l = 0; l < h.numLevels(); ++l)
    EXPECT_EQ(r.levels[static_cast<std::size_t>(l)].rows(), h.level(l).num_vertices);
  EXPECT_EQ(r.vertices.rows(), openBody()->numVertices());
  EXPECT_TRUE(r.prn_joints.allFinite());
  EXPECT_TRUE(r.joints.allFinite());
  EXPECT_TRUE(r.vertices.allFinite());
  EXPECT_EQ(r.params.betas.size(), openBody()->numBetas());
  ASSERT_EQ(r.person_confidence.size(), 50u);
  for (const float c : r.person_confidence) EXPECT_TRUE(c >= 0 && c <= 1);
  // Joints nobody voted for are filled by the refinement (untrained weights vote for none).
  for (int k = 0; k < kNetJoints; ++k) {
    if (!r.voted[static_cast<std::size_t>(k)]) {
      EXPECT_TRUE(std::isnan(r.voted_joints(k, 0)));
      EXPECT_TRUE(r.prn_joints.row(k).allFinite());
    }
  }
  EXPECT_GT(r.timings.total_ms, 0);
  EXPECT_GT(net.numParameters(), 0);
  EXPECT_GT(net.flopsPerPerson().total(), 0);
}

// libtorch warns once per process that scatter_reduce "is in beta"; its warning handler is per
// thread, so a network built on one thread and run on another (the pipeline's workers) printed
// it until each running thread installed the quiet handler. (Each test is its own process.)
TEST(Net, NoBetaWarningFromAWorkerThread) {
  const LidarHmrNet net(openBody(), tinyNet(), 3);
  const TrainSample s = sampleOnBody(4, 80);
  testing::internal::CaptureStderr();
  std::thread worker([&] { (void)net.infer(cloudOf(s)); });
  worker.join();
  const std::string err = testing::internal::GetCapturedStderr();
  EXPECT_EQ(err.find("is in beta"), std::string::npos) << err;
  EXPECT_EQ(err.find("InitGoogleLogging"), std::string::npos) << err;
}

TEST(Net, LargeCropsAndBatchesAgreeWithSingleCrops) {
  const LidarHmrNet net(openBody(), tinyNet(), 3);
  const TrainSample a = sampleOnBody(2, 300), b = sampleOnBody(3, 90);
  const std::vector<NetResult> both = net.infer(std::vector<PointCloud>{cloudOf(a), cloudOf(b)});
  ASSERT_EQ(both.size(), 2u);
  EXPECT_EQ(both[0].person_confidence.size(), 300u);  // non-sampled points get a value too
  const NetResult single = net.infer(cloudOf(b));
  EXPECT_LT((single.prn_joints - both[1].prn_joints).cwiseAbs().maxCoeff(), 1e-4);
  EXPECT_LT((single.levels[0] - both[1].levels[0]).cwiseAbs().maxCoeff(), 1e-4);
}

// The flip test's joints are the mean of the crop's and of its mirror image's (brought back, left
// and right swapped), each as the network without it gives them.
TEST(Net, TheFlipTestAveragesTheCropAndItsMirrorImage) {
  using Joints15 = Eigen::Matrix<double, kNetJoints, 3, Eigen::RowMajor>;
  NetConfig with = tinyNet(), without = tinyNet();
  with.flip_test = true;
  without.flip_test = false;
  const LidarHmrNet net(openBody(), with, 3), plain(openBody(), without, 3);
  // A crop centred on the x axis, where the network's frame is the sensor's, and its mirror
  // image across the vertical plane through the sensor and the crop.
  PointCloud crop = cloudOf(sampleOnBody(4, 150)), mirrored;
  float lo = crop.points[0].y(), hi = lo;
  for (const auto& p : crop.points) lo = std::min(lo, p.y()), hi = std::max(hi, p.y());
  for (auto& p : crop.points) p.y() -= 0.5f * (lo + hi);
  for (const auto& p : crop.points) mirrored.points.emplace_back(p.x(), -p.y(), p.z());
  const auto mirror = [](const Joints15& j) {
    Joints15 out;
    for (int e = 0; e < kNetJoints; ++e) {
      const int twin =
          kMirrorJoint[static_cast<std::size_t>(kEvalJoints[static_cast<std::size_t>(e)])];
      const auto k = std::find(kEvalJoints.begin(), kEvalJoints.end(), twin) - kEvalJoints.begin();
      out.row(e) << j(k, 0), -j(k, 1), j(k, 2);
    }
    return out;
  };
  const Joints15 a = plain.infer(crop).prn_joints, b = plain.infer(mirrored).prn_joints;
  ASSERT_GT((a - mirror(b)).cwiseAbs().maxCoeff(), 1e-3);  // the plain network is not symmetric
  const NetResult r = net.infer(crop);
  EXPECT_LT((r.prn_joints - 0.5 * (a + mirror(b))).cwiseAbs().maxCoeff(), 1e-4);
  // So the flip-tested network is: the mirror image gives the mirrored joints.
  EXPECT_LT((net.infer(mirrored).prn_joints - mirror(r.prn_joints)).cwiseAbs().maxCoeff(), 1e-4);
}

TEST(Net, EmptyCropIsAnInputError) {
  const LidarHmrNet net(openBody(), tinyNet(), 3);
  PointCloud empty;
  try {
    net.infer(empty);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no points"), std::string::npos) << e.what();
  }
  PointCloud nan;
  nan.points.assign(3, Eigen::Vector3f::Constant(std::nanf("")));
  EXPECT_THROW(net.infer(nan), InputError);
}

TrainConfig tinyTraining(int prn_steps, int e2e_steps) {
  TrainConfig c;
  c.net = tinyNet();
  c.seed = 5;
  c.threads = 2;
  c.prn_steps = prn_steps;
  c.e2e_steps = e2e_steps;
  c.prn_batch = 4;
  c.e2e_batch = 2;
  c.lr = 2e-3;
  c.val_samples = 2;
  c.val_steps = 1000;
  c.log_steps = 1;
  return c;
}

SampleSource fourSamples() {
  return [](std::uint64_t i) { return sampleOnBody(100 + i % 4); };
}

TEST(Net, AFewStepsOnFourSamplesLowerTheLoss) {
  const auto dir = tempDir("steps");
  TrainConfig cfg = tinyTraining(20, 4);
  cfg.e2e_batch = 4;  // the same four samples every step
  cfg.lr = 5e-4;
  Trainer trainer(openBody(), cfg, dir, fourSamples(), fourSamples());
  const TrainSummary s = trainer.run();
  ASSERT_EQ(s.steps, 24);
  const auto mean = [&](int from, int to) {
    double sum = 0;
    for (int i = from; i < to; ++i) sum += s.log[static_cast<std::size_t>(i)].loss;
    return sum / (to - from);
  };
  EXPECT_LT(mean(16, 20), mean(0, 4)) << "PRN stage";
  EXPECT_EQ(s.log[20].stage, "e2e");
  // Adam's first end-to-end step may overshoot; the last steps are below the first.
  EXPECT_LT(std::min(s.log[22].loss, s.log[23].loss), s.log[20].loss) << "end-to-end stage";
  for (int i = 20; i < 24; ++i) {
    const TrainStep& e = s.log[static_cast<std::size_t>(i)];
    std::printf("  e2e step %d: loss %.2f\n", i, e.loss);
    // The untrained MRN's mesh makes degenerate MeshIK fits: no step may be skipped for them.
    EXPECT_EQ(e.terms.count("skipped"), 0u) << "step " << e.step << " had a non-finite gradient";
  }
  EXPECT_TRUE(std::filesystem::exists(dir / "weights.pt"));
  EXPECT_TRUE(std::filesystem::exists(dir / "train.log"));
  const LidarHmrNet loaded = LidarHmrNet::load(dir / "weights.pt", openBody());
  EXPECT_EQ(loaded.config(), tinyNet());
  std::filesystem::remove_all(dir);
}

TEST(Net, ResumeContinuesWithTheSameLosses) {
  const auto a = tempDir("resume_a"), b = tempDir("resume_b");
  const TrainConfig cfg = tinyTraining(2, 1);
  Trainer whole(openBody(), cfg, a, fourSamples(), fourSamples());
  const TrainSummary all = whole.run();
  ASSERT_EQ(all.steps, 3);
  {
    Trainer first(openBody(), cfg, b, fourSamples(), fourSamples());
    EXPECT_FALSE(first.resume());
    EXPECT_EQ(first.run({}, 2).steps, 2);  // checkpoints at the end of the call
  }
  Trainer second(openBody(), cfg, b, fourSamples(), fourSamples());
  ASSERT_TRUE(second.resume());
  EXPECT_EQ(second.stepsDone(), 2);
  const TrainSummary rest = second.run();
  ASSERT_EQ(rest.steps, 1);
  EXPECT_EQ(rest.log[0].step, 3);
  EXPECT_EQ(rest.log[0].stage, "e2e");
  EXPECT_DOUBLE_EQ(rest.log[0].loss, all.log[2].loss);
  // A checkpoint of another config is refused; the inference polish's settings may change.
  TrainConfig other = cfg;
  other.lr = 1e-4;
  Trainer wrong(openBody(), other, b, fourSamples(), fourSamples());
  EXPECT_THROW(wrong.resume(), InputError);
  TrainConfig polish = cfg;
  polish.net.ik_pose_weight = 5;
  polish.net.ik_polish_iterations = 4;
  Trainer repolished(openBody(), polish, b, fourSamples(), fourSamples());
  EXPECT_TRUE(repolished.resume());
  repolished.saveWeights(b / "repolished.pt");
  EXPECT_EQ(LidarHmrNet::load(b / "repolished.pt", openBody()).config().ik_pose_weight, 5);
  std::filesystem::remove_all(a);
  std::filesystem::remove_all(b);
}

// Stage 3 trains the shape head alone; a run made without the head takes it on at the end of
// stage 2 and then goes on exactly as a run that had it from the start (which makes the same
// first two stages); a run in stage 3 resumes exactly too.
TEST(Net, TheShapeHeadTrainsInStage3AndJoinsAnEarlierRun) {
  const auto a = tempDir("shape_a"), b = tempDir("shape_b");
  const TrainConfig plain = tinyTraining(2, 1);
  TrainConfig cfg = plain;
  cfg.net.shape_head = true;
  cfg.shape_steps = 8;
  cfg.shape_batch = 4;  // the same four samples every step
  cfg.shape_lr = 3e-3;
  Trainer whole(openBody(), cfg, a, fourSamples(), fourSamples());
  EXPECT_EQ(whole.totalSteps(), 11);
  const TrainSummary all = whole.run();
  ASSERT_EQ(all.steps, 11);
  for (int i = 3; i < 11; ++i) EXPECT_EQ(all.log[static_cast<std::size_t>(i)].stage, "shape");
  EXPECT_LT(std::min(all.log[9].loss, all.log[10].loss), all.log[3].loss) << "stage 3";
  ASSERT_FALSE(all.validations.empty());
  EXPECT_GT(all.validations.back().shape_rest_zero_cm, 0);
  {
    Trainer earlier(openBody(), plain, b, fourSamples(), fourSamples());
    const TrainSummary first = earlier.run();
    ASSERT_EQ(first.steps, 3);
    for (int i = 0; i < 3; ++i)
      EXPECT_DOUBLE_EQ(first.log[static_cast<std::size_t>(i)].loss,
                       all.log[static_cast<std::size_t>(i)].loss);
  }
  {
    Trainer joined(openBody(), cfg, b, fourSamples(), fourSamples());
    ASSERT_TRUE(joined.resume());
    const TrainSummary part = joined.run({}, 3);
    ASSERT_EQ(part.steps, 3);
    for (int i = 0; i < 3; ++i)
      EXPECT_DOUBLE_EQ(part.log[static_cast<std::size_t>(i)].loss,
                       all.log[static_cast<std::size_t>(3 + i)].loss);
  }
  Trainer rest(openBody(), cfg, b, fourSamples(), fourSamples());
  ASSERT_TRUE(rest.resume());
  EXPECT_EQ(rest.stepsDone(), 6);
  const TrainSummary tail = rest.run();
  ASSERT_EQ(tail.steps, 5);
  for (int i = 0; i < 5; ++i)
    EXPECT_DOUBLE_EQ(tail.log[static_cast<std::size_t>(i)].loss,
                     all.log[static_cast<std::size_t>(6 + i)].loss);
  // A checkpoint with a trained head does not resume without one.
  Trainer without(openBody(), plain, b, fourSamples(), fourSamples());
  HMR_EXPECT_THROW_WITH(without.resume(), InputError, "another training config");
  // The weights carry the head, whose betas centre the polishes' shape priors
  // (MeshIk.AShapeMeanCentresThePolishsBetasPrior).
  const LidarHmrNet net = LidarHmrNet::load(a / "weights.pt", openBody());
  EXPECT_TRUE(net.config().shape_head);
  const NetResult r = net.infer(cloudOf(sampleOnBody(11)));
  EXPECT_TRUE(r.params.betas.allFinite());
  EXPECT_GT(r.params.betas.norm(), 0);
  EXPECT_NE(r.params.betas, r.free_params.betas) << "the second polish refines them";
  std::filesystem::remove_all(a);
  std::filesystem::remove_all(b);
}

// The mesh-head ablation: stage 2 of a "direct" head on the PRN of an MRN run.
TEST(Net, TheDirectMeshHeadTrainsOnAnotherRunsPrn) {
  const auto a = tempDir("prn_a"), b = tempDir("prn_b");
  const TrainConfig cfg = tinyTraining(2, 1);
  Trainer first(openBody(), cfg, a, fourSamples(), fourSamples());
  ASSERT_EQ(first.run({}, 2).steps, 2);  // the PRN stage; checkpoint and weights at the end
  EXPECT_TRUE(std::filesystem::exists(a / "prn.pt")) << "the PRN at the end of stage 1";
  TrainConfig direct = cfg;
  direct.net.mesh_head = "direct";
  Trainer second(openBody(), direct, b, fourSamples(), fourSamples());
  second.startFromPrn(a / "checkpoint.pt");
  EXPECT_EQ(second.stepsDone(), 2);
  second.saveWeights(b / "start.pt");
  const LidarHmrNet na = LidarHmrNet::load(a / "weights.pt", openBody());
  const LidarHmrNet nb = LidarHmrNet::load(b / "start.pt", openBody());
  EXPECT_EQ(nb.config().mesh_head, "direct");
  const PointCloud crop = cloudOf(sampleOnBody(11));
  EXPECT_LT((na.infer(crop).prn_joints - nb.infer(crop).prn_joints).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_EQ(nb.infer(crop).levels[0].rows(), openBody()->numVertices());
  const TrainSummary rest = second.run();
  ASSERT_EQ(rest.steps, 1);
  EXPECT_EQ(rest.log[0].stage, "e2e");
  EXPECT_TRUE(std::isfinite(rest.log[0].loss));
  // A PRN of another shape, and a file that is no network, are refused by name.
  TrainConfig wider = direct;
  wider.net.channels = {16, 48};
  Trainer third(openBody(), wider, tempDir("prn_c"), fourSamples(), fourSamples());
  HMR_EXPECT_THROW_WITH(third.startFromPrn(a / "checkpoint.pt"), InputError, "of the shape");
  HMR_EXPECT_THROW_WITH(third.startFromPrn(a / "train.log"), InputError,
                        "not a readable checkpoint or weights file");
  std::filesystem::remove_all(a);
  std::filesystem::remove_all(b);
  std::filesystem::remove_all(tempDir("prn_c"));
}

// Gradual unfreezing: with e2e_prn_gradient_ramp the mesh losses' share of the PRN's gradient
// starts at 0, so the first end-to-end step moves the PRN exactly as a stop-gradient run does,
// and unlike a run that lets the whole gradient through from the start.
TEST(Net, TheRampedPrnGradientStartsAsAStopGradient) {
  const auto prn_joints = [](double gradient, double ramp, const std::string& name) {
    const auto dir = tempDir(name);
    TrainConfig cfg = tinyTraining(1, 2);
    cfg.e2e_prn_gradient = gradient;
    cfg.e2e_prn_gradient_ramp = ramp;
    Trainer t(openBody(), cfg, dir, fourSamples(), fourSamples());
    t.run({}, 2);  // the PRN step and the first end-to-end step
    const Eigen::MatrixXd j = LidarHmrNet::load(dir / "weights.pt", openBody())
                                  .infer(cloudOf(sampleOnBody(11)))
                                  .prn_joints;
    std::filesystem::remove_all(dir);
    return j;
  };
  const Eigen::MatrixXd stopped = prn_joints(0, 0, "ramp_a"), ramped = prn_joints(1, 1, "ramp_b"),
                        open = prn_joints(1, 0, "ramp_c");
  EXPECT_EQ((stopped - ramped).cwiseAbs().maxCoeff(), 0);
  EXPECT_GT((stopped - open).cwiseAbs().maxCoeff(), 0) << "the mesh losses reached the PRN";
  TrainConfig bad = tinyTraining(1, 1);
  bad.e2e_prn_gradient_ramp = 2;
  EXPECT_NE(bad.Check().find("e2e_prn_gradient_ramp must lie in [0, 1]"), std::string::npos)
      << bad.Check();
}

// The libtorch MeshIK against the solve layer's MeshIk on model meshes. The torch layer runs the
// solve layer's algorithm (free Procrustes fits in kinematic order with the other joints' share
// removed, linear shape solve) without its final Gauss-Newton polish: with the same options and
// polish_iterations = 0 both agree within 1 mm (float round-off of two implementations); against
// the default, polished solver the tolerance is what the un-polished alternation leaves.
TEST(Net, MeshIkAgreesWithTheSolveLayer) {
  const NetConfig cfg = tinyNet();
  const LidarHmrNet net(openBody(), cfg, 3);
  MeshIkOptions same;
  same.pose_sweeps = cfg.ik_pose_sweeps;
  same.shape_rounds = cfg.ik_shape_rounds;
  same.polish_iterations = 0;
  const MeshIk mirror(openBody(), same), solver(openBody());
  double worst_mirror = 0, worst_solver = 0, worst_truth = 0;
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    const BodyParams truth = randomBody(seed);
    const Points3 mesh = openBody()->forward(truth).vertices;
    const LidarHmrNet::IkResult t = net.meshIk(mesh);
    worst_mirror = std::max(worst_mirror,
                            (t.vertices - mirror.solve(mesh).vertices).rowwise().norm().maxCoeff());
    worst_solver =
        std::max(worst_solver, (t.vertices - solver.solve(mesh).vertices).rowwise().norm().mean());
    worst_truth = std::max(worst_truth, (t.vertices - mesh).rowwise().norm().mean());
    const Points3 again = openBody()->forward(t.params).vertices;  // the params give the mesh
    EXPECT_LT((again - t.vertices).rowwise().norm().maxCoeff(), 1e-6);
  }
  std::printf(
      "torch MeshIK: vs solve MeshIk without polish (same sweeps): worst vertex %.3f mm; "
      "vs the polished solver: worst mean %.2f mm; vs the true mesh: worst mean %.2f mm\n",
      worst_mirror * 1000, worst_solver * 1000, worst_truth * 1000);
  EXPECT_LT(worst_mirror, 0.001);
  EXPECT_LT(worst_solver, 0.02);
  EXPECT_LT(worst_truth, 0.02);
  EXPECT_THROW(net.meshIk(Points3::Zero(10, 3)), InputError);
}

// The shipped weights (resources/lidar_hmr.pt, made by `hmr train --config resources/train.json`)
// load with the built OpenBody model, have the config's network, and give on fixed crops the
// errors recorded when they shipped (within 0.5 cm: round-off differs between BLAS builds).
TEST(Net, ShippedWeightsLoadAndGiveTheRecordedErrors) {
  const std::filesystem::path weights = std::filesystem::path(HMR_TEST_RESOURCES) / "lidar_hmr.pt";
  ASSERT_TRUE(std::filesystem::exists(weights)) << weights;
  const LidarHmrNet net = LidarHmrNet::load(weights, openBody());
  const TrainConfig shipped =
      trainConfigFromJson(readJsonFile(std::filesystem::path(HMR_TEST_RESOURCES) / "train.json"),
                          "resources/train.json");
  EXPECT_EQ(net.config(), shipped.net);
  // HDL-64E crops at 8-15 m as the generator makes them (the sampler's own poses).
  const PoseSampler sampler(nullptr, openBody()->numBetas());
  PersonSynthOptions o;
  o.min_distance_m = 8;
  o.max_distance_m = 15;
  o.occluder_probability = 0;
  double joints = 0, vertices = 0;
  constexpr int kCrops = 8;
  for (int i = 0; i < kCrops; ++i) {
    const PersonSample s = synthesizePerson(*openBody(), sampler, builtinSensor("hdl64e"), o,
                                            500 + static_cast<std::uint64_t>(i));
    PointCloud crop;
    crop.points = s.points;
    const NetResult r = net.infer(crop);
    joints += (r.joints - s.joints).rowwise().norm().mean();
    vertices += (r.vertices - s.vertices).rowwise().norm().mean();
  }
  const double mpjpe_cm = 100 * joints / kCrops, mpvpe_cm = 100 * vertices / kCrops;
  std::printf("shipped weights on %d fixed HDL-64E crops: MPJPE %.2f cm, MPVPE %.2f cm\n", kCrops,
              mpjpe_cm, mpvpe_cm);
  EXPECT_NEAR(mpjpe_cm, kShippedMpjpeCm, 0.5);
  EXPECT_NEAR(mpvpe_cm, kShippedMpvpeCm, 0.5);
}

TEST(Net, WeightsForAnotherBodyModelAreRefused) {
  const auto dir = tempDir("weights");
  const LidarHmrNet net(openBody(), tinyNet(), 3);
  net.save(dir / "w.pt");
  EXPECT_NO_THROW(LidarHmrNet::load(dir / "w.pt", openBody()));
  BodyModelData other = openBody()->data();
  other.v_template(0, 0) += 0.01;
  const auto model2 = std::make_shared<const BodyModel>(other);
  try {
    LidarHmrNet::load(dir / "w.pt", model2);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("another body model"), std::string::npos) << e.what();
  }
  EXPECT_NE(bodyModelHash(*model2), bodyModelHash(*openBody()));
  std::ofstream(dir / "junk.pt") << "not a weights file";
  EXPECT_THROW(LidarHmrNet::load(dir / "junk.pt", openBody()), InputError);
  EXPECT_THROW(LidarHmrNet::load(dir / "missing.pt", openBody()), InputError);
  std::filesystem::remove_all(dir);
}

TEST(Net, ConfigJsonRoundTripsAndRefusesUnknownKeys) {
  TrainConfig c = tinyTraining(1, 2);
  EXPECT_EQ(trainConfigFromJson(toJson(c), "cfg"), c);
  nlohmann::json j = toJson(c);
  j["net"]["bogus"] = 1;
  EXPECT_THROW(trainConfigFromJson(j, "cfg"), InputError);
  j = toJson(c);
  j["net"]["channels"] = {16};
  EXPECT_THROW(trainConfigFromJson(j, "cfg"), InputError);
  const std::vector<int> few = resampleIndices(3, 8, 1), many = resampleIndices(100, 8, 1);
  EXPECT_EQ(few.size(), 8u);
  for (int i = 0; i < 3; ++i) EXPECT_NE(std::find(few.begin(), few.end(), i), few.end());
  std::set<int> unique(many.begin(), many.end());
  EXPECT_EQ(unique.size(), 8u);
}

}  // namespace
}  // namespace hmr

// Retargeting the shared motion clips onto OpenBody.
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <spdlog/sinks/ostream_sink.h>

#include <set>
#include <sstream>

#include "hmr/body/model_npz.h"
#include "hmr/core/error.h"
#include "hmr/core/log.h"
#include "hmr/sim/bvh.h"
#include "hmr/sim/pose_sampler.h"
#include "shared_dirs.h"
#include "test_util.h"

namespace hmr {
namespace {

const BodyModel& openBody() {
  static const BodyModel m = loadBodyModel(HMR_TEST_MODEL);
  return m;
}
const std::string kMotions = test::sharedMotionsDir().string();

void expectWalkLooksRight(const PoseClip& clip) {
  ASSERT_GT(clip.frames.size(), 10u);
  int bent = 0;
  for (const BodyParams& f : clip.frames) {
    BodyParams p = f;
    p.transl.setZero();
    const BodyOutput out = openBody().forward(p);
    // Feet under the hips (model frame: y up), the head on top.
    EXPECT_LT(out.joints(7, 1), out.joints(1, 1) - 0.45);
    EXPECT_LT(out.joints(8, 1), out.joints(2, 1) - 0.45);
    EXPECT_GT(out.joints(15, 1), out.joints(0, 1) + 0.4);
    // Knees bend forward: the shank swings backwards, a positive rotation about x.
    for (const int knee : {4, 5}) {
      EXPECT_GT(f.pose(knee, 0), -0.15) << clip.name;
      bent += f.pose(knee, 0) > 0.35 ? 1 : 0;
    }
  }
  EXPECT_GT(bent, static_cast<int>(clip.frames.size()) / 4)
      << clip.name << ": the knees hardly bend";
}

TEST(Retarget, CmuWalkKeepsFeetUnderHipsAndKneesBendingForward) {
  HMR_SKIP_WITHOUT_SHARED_MOTIONS();
  expectWalkLooksRight(retargetBvh(readBvh(kMotions + "/cmu/07_01.bvh"), openBody()));
}

TEST(Retarget, MakeHumanWalkToo) {
  HMR_SKIP_WITHOUT_SHARED_MOTIONS();
  expectWalkLooksRight(retargetBvh(readBvh(kMotions + "/walk1.bvh"), openBody()));
}

TEST(Retarget, WalksMoveForwardAtWalkingSpeed) {
  HMR_SKIP_WITHOUT_SHARED_MOTIONS();
  const PoseClip clip = retargetBvh(readBvh(kMotions + "/cmu/07_01.bvh"), openBody());
  const Eigen::Vector3d travel = clip.frames.back().transl - clip.frames.front().transl;
  const double speed = Eigen::Vector2d(travel.x(), travel.z()).norm() /
                       (static_cast<double>(clip.frames.size()) / clip.fps);
  EXPECT_GT(speed, 0.7);
  EXPECT_LT(speed, 2.0);
}

TEST(Retarget, UnknownSkeletonsListTheConventions) {
  const BvhMotion m = parseBvh(
      "HIERARCHY\nROOT Body\n{\nOFFSET 0 0 0\nCHANNELS 3 Xrotation Yrotation "
      "Zrotation\n}\nMOTION\nFrames: 1\nFrame Time: 0.1\n0 0 0\n",
      "odd.bvh");
  HMR_EXPECT_THROW_WITH(retargetBvh(m, openBody()), InputError,
                        "match no known convention (known: 'CMU MotionBuilder");
}

TEST(Retarget, MirroringTwiceIsTheIdentity) {
  HMR_SKIP_WITHOUT_SHARED_MOTIONS();
  const PoseClip clip = retargetBvh(readBvh(kMotions + "/cmu/02_01.bvh"), openBody());
  const BodyParams p = clip.frames[40];
  const BodyParams back = mirrorParams(mirrorParams(p));
  EXPECT_TRUE(back.pose.isApprox(p.pose));
  // A mirrored pose is the mirror image of the mesh.
  BodyParams q = p;
  q.transl.setZero();
  const BodyOutput a = openBody().forward(q), b = openBody().forward(mirrorParams(q));
  const auto& mirror = openBody().data().mirror;
  double worst = 0;
  for (Eigen::Index i = 0; i < a.vertices.rows(); ++i) {
    Eigen::RowVector3d m = b.vertices.row(mirror[static_cast<std::size_t>(i)]);
    m.x() = -m.x();
    worst = std::max(worst, (a.vertices.row(i) - m).norm());
  }
  EXPECT_LT(worst, 0.01);
}

TEST(PoseSampler, ProceduralPosesRespectJointLimitsAndAreDeterministic) {
  const PoseSampler sampler(nullptr, 10);
  for (int a = 1; a <= 8; ++a) {
    std::mt19937_64 rng(a);
    const BodyParams p = sampler.procedural(static_cast<Activity>(a), rng);
    BodyParams clamped = p;
    applyJointLimits(clamped);
    EXPECT_TRUE(clamped.pose.isApprox(p.pose)) << activityName(static_cast<Activity>(a));
    std::mt19937_64 again(a);
    EXPECT_EQ(sampler.procedural(static_cast<Activity>(a), again).pose, p.pose);
  }
  std::mt19937_64 rng(3);
  double sum = 0, sum2 = 0;
  for (int i = 0; i < 400; ++i) {
    const PoseSample s = sampler.sample(rng);
    sum += s.params.betas[0];
    sum2 += s.params.betas[0] * s.params.betas[0];
  }
  EXPECT_NEAR(sum / 400, 0.0, 0.2);
  EXPECT_NEAR(sum2 / 400, 1.0, 0.25);
}

TEST(PoseSampler, TrainAndHeldOutClipsAreDisjointAndCoverTheLibrary) {
  const auto library = [](int n) {
    MotionLibrary lib;
    for (int i = 0; i < n; ++i) {
      PoseClip clip;
      clip.name = fmt::format("c{}", i);
      clip.frames.emplace_back();
      lib.add(clip);
    }
    return lib;
  };
  const MotionLibrary ten = library(10);
  const auto draw = [&](const MotionLibrary& lib, ClipSplit split) {
    PoseSamplerOptions o;
    o.clip_fraction = 1;
    o.clips = split;
    const PoseSampler sampler(&lib, 10, o);
    std::mt19937_64 rng(5);
    std::set<std::string> names;
    for (int i = 0; i < 300; ++i) {
      const std::string source = sampler.sample(rng).source;
      names.insert(source.substr(0, source.find(':')));
    }
    return names;
  };
  EXPECT_EQ(draw(ten, ClipSplit::kHeldOut), (std::set<std::string>{"c2", "c7"}));
  EXPECT_EQ(draw(ten, ClipSplit::kTrain),
            (std::set<std::string>{"c0", "c1", "c3", "c4", "c5", "c6", "c8", "c9"}));
  EXPECT_EQ(draw(ten, ClipSplit::kAll).size(), 10u);
  // Two clips leave none held out: that split gives procedural poses only.
  for (const std::string& s : draw(library(2), ClipSplit::kHeldOut)) EXPECT_NE(s, "c0") << s;
  EXPECT_FALSE(draw(library(2), ClipSplit::kHeldOut).count("c1"));
  EXPECT_EQ(parseClipSplit("held-out", "--poses"), ClipSplit::kHeldOut);
  HMR_EXPECT_THROW_WITH(parseClipSplit("test", "--poses"), InputError,
                        "--poses 'test': expected all, train or held-out");
}

TEST(MotionLibrary, LoadsTheSharedClipsAndRejectsEmptyFolders) {
  HMR_SKIP_WITHOUT_SHARED_MOTIONS();
  const MotionLibrary lib = MotionLibrary::load(kMotions, openBody());
  EXPECT_GE(lib.clips().size(), 28u);
  EXPECT_GT(lib.totalFrames(), 10000u);
  test::TempDir dir;
  HMR_EXPECT_THROW_WITH(MotionLibrary::load(dir.path(), openBody()), InputError,
                        "holds no usable .bvh clip");
  HMR_EXPECT_THROW_WITH(MotionLibrary::load(dir / "none", openBody()), InputError,
                        "does not exist");
}

TEST(MotionLibrary, SkipsABadClipWithAWarningOnTheLog) {
  HMR_SKIP_WITHOUT_SHARED_MOTIONS();
  test::TempDir dir;
  std::filesystem::copy_file(kMotions + "/walk1.bvh", dir / "walk1.bvh");
  test::writeText(dir / "broken.bvh", "HIERARCHY\nROOT\n");
  std::ostringstream log;
  logger().sinks().push_back(std::make_shared<spdlog::sinks::ostream_sink_mt>(log));
  const MotionLibrary lib = MotionLibrary::load(dir.path(), openBody());
  logger().sinks().pop_back();
  EXPECT_EQ(lib.clips().size(), 1u);
  EXPECT_NE(log.str().find("skipped a motion clip: "), std::string::npos) << log.str();
  EXPECT_NE(log.str().find("broken.bvh"), std::string::npos) << log.str();
}

}  // namespace
}  // namespace hmr

// Retargeting the shared motion clips onto OpenBody.
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <spdlog/sinks/ostream_sink.h>

#include <map>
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

TEST(PoseSampler, SplitsHoldOutWholeSubjectsAndActivities) {
  // CMU-style names and INDEX.tsv activities, as MotionLibrary::load sets them.
  const std::vector<std::pair<std::string, std::string>> clips = {
      {"02_01", "walk"},
      {"02_03", "run/jog"},
      {"03_01", "walk on uneven terrain"},
      {"07_04", "slow walk"},
      {"09_12", "navigate - walk forward"},
      {"dance1", "dance"},
      {"walk1", "walk"}};
  MotionLibrary lib;
  for (const auto& [name, activity] : clips) {
    PoseClip clip;
    clip.name = name;
    clip.activity = activity;
    clip.frames.emplace_back();
    lib.add(clip);
  }
  const auto draw = [&](ClipSplit split, double clip_fraction) {
    PoseSamplerOptions o;
    o.clip_fraction = o.held_out_clip_fraction = clip_fraction;
    o.clips = split;
    const PoseSampler sampler(&lib, 10, o);
    std::mt19937_64 rng(5);
    std::set<std::string> names;
    for (int i = 0; i < 400; ++i) {
      const std::string source = sampler.sample(rng).source;
      names.insert(source.substr(0, source.find(':')));
    }
    return names;
  };
  using Names = std::set<std::string>;
  EXPECT_EQ(draw(ClipSplit::kTrain, 1), (Names{"02_01", "07_04", "walk1"}));
  EXPECT_EQ(draw(ClipSplit::kVal, 1), (Names{"03_01"}));
  EXPECT_EQ(draw(ClipSplit::kTest, 1), (Names{"02_03", "09_12", "dance1"}));
  EXPECT_EQ(draw(ClipSplit::kHeldOut, 1), (Names{"02_03", "03_01", "09_12", "dance1"}));
  EXPECT_EQ(draw(ClipSplit::kAll, 1).size(), clips.size());
  // Procedural poses: carry is test only, phone val only.
  EXPECT_EQ(draw(ClipSplit::kTest, 0), (Names{"carry"}));
  EXPECT_EQ(draw(ClipSplit::kVal, 0), (Names{"phone"}));
  EXPECT_EQ(draw(ClipSplit::kTrain, 0), (Names{"stand", "idle", "turn", "gesture", "bend", "sit"}));
  EXPECT_EQ(draw(ClipSplit::kAll, 0).size(), 8u);
  // The earlier split, by index: every fifth clip in sorted order, every procedural activity.
  EXPECT_EQ(draw(ClipSplit::kFifthHeldOut, 1), (Names{"03_01"}));  // index 2
  EXPECT_EQ(draw(ClipSplit::kFifthTrain, 1).size(), clips.size() - 1);
  EXPECT_EQ(draw(ClipSplit::kFifthHeldOut, 0).size(), 8u);
  // A library of the user's own clips is all train: the held-out splits are procedural.
  MotionLibrary own;
  PoseClip c;
  c.name = "my_clip";
  c.activity = "walk";
  c.frames.emplace_back();
  own.add(c);
  EXPECT_EQ(splitOfClip(own.clips()[0]), ClipSplit::kTrain);
  EXPECT_EQ(parseClipSplit("held-out", "--poses"), ClipSplit::kHeldOut);
  EXPECT_EQ(parseClipSplit("test", "--poses"), ClipSplit::kTest);
  HMR_EXPECT_THROW_WITH(parseClipSplit("eval", "--poses"), InputError,
                        "--poses 'eval': expected all, train, val, test, held-out, fifth-train or "
                        "fifth-held-out");
}

TEST(MotionLibrary, LoadsTheSharedClipsAndRejectsEmptyFolders) {
  HMR_SKIP_WITHOUT_SHARED_MOTIONS();
  const MotionLibrary lib = MotionLibrary::load(kMotions, openBody());
  EXPECT_GE(lib.clips().size(), 28u);
  EXPECT_GT(lib.totalFrames(), 10000u);
  // The activities come from INDEX.tsv, else the file name; the splits follow them.
  std::map<std::string, const PoseClip*> by_name;
  for (const PoseClip& c : lib.clips()) by_name[c.name] = &c;
  ASSERT_TRUE(by_name.contains("02_03") && by_name.contains("dance1") && by_name.contains("03_01"));
  EXPECT_EQ(by_name["02_03"]->activity, "run/jog");
  EXPECT_EQ(by_name["dance1"]->activity, "dance");
  EXPECT_EQ(splitOfClip(*by_name["02_03"]), ClipSplit::kTest);
  EXPECT_EQ(splitOfClip(*by_name["03_01"]), ClipSplit::kVal);
  EXPECT_EQ(splitOfClip(*by_name["07_01"]), ClipSplit::kTrain);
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

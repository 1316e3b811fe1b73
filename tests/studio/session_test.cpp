// The studio's editing session without a window (and without X): overlapping refits on two
// persons, fast repeated drags, undo and redo while a refit runs, add and delete during a refit,
// a frame change during a refit, and the recovery round trip. Each case checks the exact person
// states after every undo and redo. Runs in the sanitizer build too.
#include "session.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <map>
#include <random>

#include "hmr/body/rotation.h"
#include "hmr/core/error.h"
#include "hmr/io/json_file.h"
#include "hmr/io/point_cloud.h"
#include "hmr/plugins/builtin_readers.h"
#include "hmr/sim/synth.h"
#include "shared_assets.h"

namespace fs = std::filesystem;

namespace hmr::studio {
namespace {

using test::openBody;

// An empty folder `name` (with seq/) in the temporary directory; the built-in readers.
fs::path freshDir(const std::string& name) {
  builtinReaders();
  const fs::path dir = fs::temp_directory_path() / name;
  fs::remove_all(dir);
  fs::create_directories(dir / "seq");
  return dir;
}

// A document with small refits (one round of `iterations` over at most `max_points` points,
// no turned hypotheses): the sanitizer build runs these tests too.
std::shared_ptr<Document> smallRefitDocument(int iterations, int max_points) {
  DocumentOptions o;
  o.refit.fit.rounds = 1;
  o.refit.fit.iterations_per_round = iterations;
  o.refit.fit.max_points = max_points;
  o.refit.drag_iterations = 3;
  o.refit.drag_max_points = 30;
  o.refit.flip_hypotheses = false;
  o.user = "session-test";
  static auto model = std::make_shared<const BodyModel>(openBody());
  static auto prior = std::make_shared<const PosePrior>(test::shippedPosePrior());
  return std::make_shared<Document>(model, prior, o);
}

// A person as the engine would give it: `params` (its body), its points as the crop, a box
// around `center`.
StudioPerson engineBody(int id, const BodyParams& params, std::vector<Eigen::Vector3f> points,
                        const Eigen::Vector3d& center) {
  StudioPerson p;
  p.result.id = id;
  p.result.reconstructed = true;
  p.result.params = params;
  const BodyOutput body = openBody().forward(params);
  p.result.joints = body.joints;
  p.result.vertices = body.vertices;
  p.result.num_points = static_cast<int>(points.size());
  p.result.crop.points = std::move(points);
  p.result.engine = "test";
  p.result.box.center = center;
  p.result.box.size = Eigen::Vector3d(1.2, 1.2, 2.2);
  p.reference = params;
  return p;
}

// `frames` (their persons' points added to their clouds) written to dir/seq as PCD and to
// dir/results as hmr run would have (a reopened project reads them), opened in `doc` and
// installed.
void openFrames(const fs::path& dir, Document& doc, std::vector<StudioFrame> frames) {
  fs::create_directories(dir / "results");
  for (std::size_t f = 0; f < frames.size(); ++f) {
    StudioFrame& frame = frames[f];
    for (const StudioPerson& p : frame.persons)
      frame.frame.cloud.points.insert(frame.frame.cloud.points.end(), p.result.crop.points.begin(),
                                      p.result.crop.points.end());
    frame.loaded = true;
    writePcd(dir / "seq" / fmt::format("{:06d}.pcd", f), frame.frame.cloud);
    FrameResult cached;
    cached.id = fmt::format("{:06d}", f);
    cached.body_model = openBody().data().name;
    for (const StudioPerson& p : frame.persons) cached.persons.push_back(p.result);
    writeJsonFile(dir / "results" / (cached.id + ".json"), frameResultToJson(cached));
  }
  doc.open(dir / "seq", dir / "results");
  for (std::size_t f = 0; f < frames.size(); ++f) doc.install(f, std::move(frames[f]));
}

// Two frames of three generated persons each, installed by hand (no engine run).
struct Fixture {
  fs::path dir;
  std::shared_ptr<Document> doc;
  std::unique_ptr<Session> session;

  explicit Fixture(const std::string& name) {
    dir = freshDir("hmr_session_test_" + name);
    doc = smallRefitDocument(6, 60);
    const PoseSampler sampler(nullptr, openBody().numBetas());
    PersonSynthOptions po;
    po.occluder_probability = 0;
    std::vector<StudioFrame> frames(2);
    for (std::size_t f = 0; f < frames.size(); ++f) {
      for (int i = 0; i < 3; ++i) {
        const PersonSample s = synthesizePerson(openBody(), sampler, builtinSensor("hdl64e"), po,
                                                100 * f + static_cast<std::uint64_t>(i));
        BodyParams engine = s.params;
        engine.pose.row(18) += Eigen::RowVector3d(0.2, 0.3, 0.0);  // not quite right
        Eigen::Vector3d c = Eigen::Vector3d::Zero();
        for (const auto& q : s.points) c += q.cast<double>();
        frames[f].persons.push_back(
            engineBody(i, engine, s.points, c / static_cast<double>(s.points.size())));
      }
    }
    openFrames(dir, *doc, std::move(frames));
    session = std::make_unique<Session>(doc);
  }
  StudioPerson& at(std::size_t frame, int id) {
    for (StudioPerson& p : doc->frame(frame).persons)
      if (p.result.id == id) return p;
    throw std::runtime_error("no such person");
  }
  // The body the final refit gives for `state` (deterministic: from its reference).
  BodyParams finalBody(const StudioPerson& state) const {
    return doc->refit(state, RefitMode::kFinal).params;
  }
};

bool sameParams(const BodyParams& a, const BodyParams& b) {
  return a.pose == b.pose && a.betas == b.betas && a.transl == b.transl;
}

void expectState(const StudioPerson& got, const StudioPerson& want, const std::string& what) {
  EXPECT_TRUE(sameParams(got.result.params, want.result.params)) << what << ": body";
  EXPECT_EQ(got.user_set, want.user_set) << what << ": corrected joints";
  EXPECT_EQ(got.corrections().positions, want.corrections().positions) << what << ": keypoints";
  EXPECT_EQ(got.deleted, want.deleted) << what << ": deleted";
  EXPECT_EQ(got.refit_pending, want.refit_pending) << what << ": refit pending";
}

const int kWrist = 20;  // left_wrist
const int kKnee = 4;    // left_knee

Eigen::Vector3d offset(const StudioPerson& p, int joint, double dz) {
  return p.result.joints.row(joint).transpose() + Eigen::Vector3d(0.05, 0.0, dz);
}

TEST(Session, OverlappingRefitsOnTwoPersonsUndoInOrder) {
  Fixture fx("overlap");
  Session& s = *fx.session;
  const StudioPerson a0 = fx.at(0, 0), b0 = fx.at(0, 1);
  ASSERT_TRUE(s.moveJoint({0, 0}, kWrist, offset(a0, kWrist, 0.1)));
  ASSERT_TRUE(s.moveJoint({0, 1}, kKnee, offset(b0, kKnee, 0.08)));  // while A's refit runs
  EXPECT_EQ(s.history().size(), 2U);
  s.waitIdle();
  const StudioPerson a1 = fx.at(0, 0), b1 = fx.at(0, 1);
  EXPECT_FALSE(a1.refit_pending);
  EXPECT_FALSE(b1.refit_pending);
  EXPECT_TRUE(sameParams(a1.result.params, fx.finalBody(a1))) << "A got its own refit";
  EXPECT_TRUE(sameParams(b1.result.params, fx.finalBody(b1))) << "B got its own refit";
  ASSERT_TRUE(s.undo());
  expectState(fx.at(0, 1), b0, "undo 1: B as before");
  expectState(fx.at(0, 0), a1, "undo 1: A untouched");
  ASSERT_TRUE(s.undo());
  expectState(fx.at(0, 0), a0, "undo 2: A as before");
  EXPECT_FALSE(s.undo());
  s.waitIdle();
  ASSERT_TRUE(s.redo());
  expectState(fx.at(0, 0), a1, "redo 1: A refitted, nothing pending");
  ASSERT_TRUE(s.redo());
  expectState(fx.at(0, 1), b1, "redo 2: B refitted");
  EXPECT_FALSE(s.refitsPending()) << "a redo of a settled state needs no refit";
}

TEST(Session, FastRepeatedDragsAreOneStepEach) {
  Fixture fx("drags");
  Session& s = *fx.session;
  const StudioPerson a0 = fx.at(0, 0);
  const Eigen::Vector3d from = a0.result.joints.row(kWrist).transpose();
  ASSERT_TRUE(s.beginDrag({0, 0}, kWrist));
  for (int i = 1; i <= 4; ++i) s.dragTo(from + Eigen::Vector3d(0, 0, 0.02 * i));
  s.endDrag();
  const StudioPerson after_first = fx.at(0, 0);  // keypoint set, refit pending
  ASSERT_TRUE(s.beginDrag({0, 0}, kWrist));      // at once, before the first refit is done
  for (int i = 1; i <= 4; ++i) s.dragTo(from + Eigen::Vector3d(0.02 * i, 0, 0.08));
  s.endDrag();
  EXPECT_EQ(s.history().size(), 2U) << "two drags, two undo steps";
  s.waitIdle();
  const StudioPerson a2 = fx.at(0, 0);
  EXPECT_FALSE(a2.refit_pending);
  EXPECT_TRUE(sameParams(a2.result.params, fx.finalBody(a2)))
      << "the final refit, not a drag refit, stays";
  ASSERT_TRUE(s.undo());
  // The first drag's state: its keypoint, and its own final body once its refit has run again.
  EXPECT_EQ(fx.at(0, 0).corrections().positions, after_first.corrections().positions);
  s.waitIdle();
  const StudioPerson a1 = fx.at(0, 0);
  EXPECT_FALSE(a1.refit_pending);
  EXPECT_TRUE(sameParams(a1.result.params, fx.finalBody(after_first)));
  ASSERT_TRUE(s.undo());
  expectState(fx.at(0, 0), a0, "undo 2: the original body");
  ASSERT_TRUE(s.redo());
  expectState(fx.at(0, 0), a1, "redo 1: the first drag's settled body");
  ASSERT_TRUE(s.redo());
  expectState(fx.at(0, 0), a2, "redo 2");
}

TEST(Session, UndoAndRedoWhileARefitRuns) {
  Fixture fx("undo_running");
  Session& s = *fx.session;
  const StudioPerson a0 = fx.at(0, 0);
  ASSERT_TRUE(s.moveJoint({0, 0}, kWrist, offset(a0, kWrist, 0.12)));
  ASSERT_TRUE(s.undo());  // the refit is queued or running
  s.waitIdle();
  expectState(fx.at(0, 0), a0, "undo during the refit: its result is discarded");
  ASSERT_TRUE(s.redo());
  EXPECT_TRUE(fx.at(0, 0).refit_pending);
  ASSERT_TRUE(s.undo());
  ASSERT_TRUE(s.redo());
  s.waitIdle();
  const StudioPerson a1 = fx.at(0, 0);
  EXPECT_FALSE(a1.refit_pending);
  EXPECT_TRUE(sameParams(a1.result.params, fx.finalBody(a1)));
  ASSERT_TRUE(s.undo());
  expectState(fx.at(0, 0), a0, "undo after the refit");
}

TEST(Session, AddAndDeleteDuringARefit) {
  Fixture fx("add_delete");
  Session& s = *fx.session;
  const StudioPerson a0 = fx.at(0, 0);
  ASSERT_TRUE(s.moveJoint({0, 0}, kWrist, offset(a0, kWrist, 0.1)));
  ASSERT_TRUE(s.deletePerson({0, 0}));
  StudioPerson added = fx.at(0, 2);
  added.result.id = 7;
  added.added = true;
  ASSERT_TRUE(s.addPerson(0, added));
  EXPECT_FALSE(s.addPerson(0, added)) << "an id is added once";
  s.waitIdle();
  EXPECT_TRUE(fx.at(0, 0).deleted);
  EXPECT_FALSE(fx.at(0, 0).refit_pending) << "the refit finished for the deleted person's state";
  EXPECT_EQ(fx.doc->frame(0).persons.size(), 4U);
  ASSERT_TRUE(s.undo());
  EXPECT_EQ(fx.doc->frame(0).persons.size(), 3U);
  EXPECT_EQ(s.index({0, 7}), -1);
  ASSERT_TRUE(s.undo());
  EXPECT_FALSE(fx.at(0, 0).deleted);
  EXPECT_FALSE(fx.at(0, 0).refit_pending) << "the state before the delete got the refit too";
  EXPECT_TRUE(sameParams(fx.at(0, 0).result.params, fx.finalBody(fx.at(0, 0))));
  ASSERT_TRUE(s.undo());
  expectState(fx.at(0, 0), a0, "all undone");
  ASSERT_TRUE(s.redo());
  ASSERT_TRUE(s.redo());
  ASSERT_TRUE(s.redo());
  EXPECT_EQ(s.index({0, 7}), 3);
  EXPECT_TRUE(fx.at(0, 0).deleted);
}

TEST(Session, AFrameChangeDuringARefitKeepsItsResult) {
  Fixture fx("frames");
  Session& s = *fx.session;
  s.setFrame(0);
  const StudioPerson a0 = fx.at(0, 1);
  ASSERT_TRUE(s.moveJoint({0, 1}, kKnee, offset(a0, kKnee, 0.1)));
  s.setFrame(1);
  const StudioPerson b0 = fx.at(1, 1);
  ASSERT_TRUE(s.moveJoint({1, 1}, kKnee, offset(b0, kKnee, 0.1)));  // the same id, another frame
  s.waitIdle();
  EXPECT_FALSE(fx.at(0, 1).refit_pending);
  EXPECT_FALSE(fx.at(1, 1).refit_pending);
  EXPECT_TRUE(sameParams(fx.at(0, 1).result.params, fx.finalBody(fx.at(0, 1))));
  EXPECT_TRUE(sameParams(fx.at(1, 1).result.params, fx.finalBody(fx.at(1, 1))));
  ASSERT_TRUE(s.undo());
  expectState(fx.at(1, 1), b0, "frame 1 undone");
  ASSERT_TRUE(s.undo());
  expectState(fx.at(0, 1), a0, "frame 0 undone");
}

TEST(Session, UnsavedStateFollowsTheHistoryAndARestoredRecovery) {
  Fixture fx("recovery");
  Session& s = *fx.session;
  EXPECT_FALSE(s.modified());
  ASSERT_TRUE(s.moveJoint({0, 2}, kWrist, offset(fx.at(0, 2), kWrist, 0.1)));
  EXPECT_TRUE(s.modified());
  s.waitIdle();
  s.markSaved();
  EXPECT_FALSE(s.modified());
  ASSERT_TRUE(s.undo());
  EXPECT_TRUE(s.modified());
  ASSERT_TRUE(s.redo());
  EXPECT_FALSE(s.modified()) << "back at the saved position";
  ASSERT_TRUE(s.deletePerson({0, 1}));
  // The recovery file, as the window's autosave writes it, read into a fresh document.
  const fs::path recovery = fx.dir / "recovery.json";
  writeJsonFile(recovery, fx.doc->projectJson(fx.dir));
  auto doc2 = std::make_shared<Document>(
      std::make_shared<const BodyModel>(openBody()),
      std::make_shared<const PosePrior>(test::shippedPosePrior()), fx.doc->options());
  doc2->loadProject(recovery);
  StudioFrame f = doc2->loadFrame(0);
  ASSERT_EQ(f.persons.size(), 3U);
  EXPECT_TRUE(f.persons[1].deleted);
  const StudioPerson& edited = f.persons[2];
  EXPECT_TRUE(edited.user_set[kWrist]);
  EXPECT_TRUE(sameParams(edited.reference, fx.at(0, 2).reference)) << "the reference is saved";
  EXPECT_TRUE(edited.result.params.pose.isApprox(fx.at(0, 2).result.params.pose, 1e-12));
  EXPECT_EQ(edited.result.engine, "test") << "the engine column is saved";
  doc2->install(0, std::move(f));
  Session restored(doc2);
  restored.markRestored();
  EXPECT_TRUE(restored.modified()) << "restored corrections are unsaved";
  ASSERT_TRUE(restored.refit({0, 2}));
  ASSERT_TRUE(restored.undo());
  EXPECT_TRUE(restored.modified()) << "still unsaved at the restored position";
  restored.markSaved();
  EXPECT_FALSE(restored.modified());
}

// ---- tracks ----

// A sequence of 6 frames with two people walking and turning (track ids 0 and 1; the person
// ids differ from the track ids in some frames). The engine's body has the left arm wrong by
// the same rotations in every frame; `truth` holds the right bodies.
struct TrackFixture {
  static constexpr std::size_t kFrames = 6;
  fs::path dir;
  std::shared_ptr<Document> doc;
  std::unique_ptr<Session> session;
  std::map<std::pair<std::size_t, int>, BodyParams> truth;   // (frame, track) -> true body
  std::map<std::pair<std::size_t, int>, BodyParams> steady;  // the engine's, without jitter

  // jitter: track 0's engine bodies also have every joint rotation off by random angles (0.06
  // rad per axis), different in every frame, and the people stand nearly still (0.03 m a frame, no
  // turn: slower than a walk, so the track stage turns round no body facing across its path).
  explicit TrackFixture(const std::string& name, bool jitter = false) {
    dir = freshDir("hmr_session_track_test_" + name);
    doc = smallRefitDocument(8, 80);
    const PoseSampler sampler(nullptr, openBody().numBetas());
    PersonSynthOptions po;
    po.occluder_probability = 0;
    std::vector<StudioFrame> frames(kFrames);
    std::mt19937_64 rng(3);
    std::normal_distribution<double> noise(0, 0.06);
    for (int track = 0; track < 2; ++track) {
      const PersonSample s =
          synthesizePerson(openBody(), sampler, builtinSensor("hdl64e"), po, 7 + track);
      const Eigen::Vector3d pelvis0 = openBody().forward(s.params).joints.row(0).transpose();
      for (std::size_t f = 0; f < kFrames; ++f) {
        // Frame f: the person turned by 0.15 f rad about the vertical and moved 0.3 f m.
        const Eigen::Matrix3d r = Eigen::AngleAxisd((jitter ? 0.0 : 0.15) * static_cast<double>(f),
                                                    Eigen::Vector3d::UnitZ())
                                      .toRotationMatrix();
        const Eigen::Vector3d t((jitter ? 0.03 : 0.3) * static_cast<double>(f), 3.0 * track, 0);
        BodyParams body = s.params;
        body.pose.row(0) =
            matrixToAxisAngle(r * axisAngleToMatrix(s.params.pose.row(0).transpose())).transpose();
        body.transl = r * pelvis0 + t - (pelvis0 - s.params.transl);
        truth[{f, track}] = body;
        BodyParams engine = body;
        engine.pose.row(16) += Eigen::RowVector3d(0.0, 0.0, 0.6);  // the arm is wrong
        engine.pose.row(18) += Eigen::RowVector3d(0.0, 0.5, 0.0);
        steady[{f, track}] = engine;
        for (int j = 1; jitter && track == 0 && j < kNumJoints; ++j)
          for (int a = 0; a < 3; ++a) engine.pose(j, a) += noise(rng);
        std::vector<Eigen::Vector3f> points;
        for (const auto& q : s.points) points.push_back((r * q.cast<double>() + t).cast<float>());
        StudioPerson p = engineBody((f == 3 && track == 1) ? 5 : track, engine, std::move(points),
                                    openBody().forward(engine).joints.row(0).transpose());
        p.result.track_id = track;
        p.result.person_score = 0.9;
        frames[f].persons.push_back(std::move(p));
      }
    }
    openFrames(dir, *doc, std::move(frames));
    session = std::make_unique<Session>(doc);
  }
  const StudioPerson& of(std::size_t frame, int track) const {
    for (const StudioPerson& p : doc->frame(frame).persons)
      if (p.result.track_id == track) return p;
    throw std::runtime_error("no such track in the frame");
  }
  PersonKey key(std::size_t frame, int track) const { return {frame, of(frame, track).result.id}; }
  // The mean distance of the left arm's joints (shoulder, elbow, wrist) from the truth.
  double armError(std::size_t frame, int track) const {
    const JointPositions want = openBody().forward(truth.at({frame, track})).joints;
    double e = 0;
    for (int j : {16, 18, 20}) e += (of(frame, track).result.joints.row(j) - want.row(j)).norm();
    return e / 3;
  }
  // The mean distance of all joints from the engine's body without the jitter.
  double jitterError(std::size_t frame, int track) const {
    const JointPositions want = openBody().forward(steady.at({frame, track})).joints;
    return (of(frame, track).result.joints - want).rowwise().norm().mean();
  }
  // The mean distance of all joints from the truth.
  double error(std::size_t frame, int track) const {
    const JointPositions want = openBody().forward(truth.at({frame, track})).joints;
    return (of(frame, track).result.joints - want).rowwise().norm().mean();
  }
};

// A correction of the arm on frame 0, propagated over the next 4 frames of its track: the
// corrected joints move with the person (who walks and turns), every one of those frames is
// refitted and its arm comes right; one undo step takes all of it back, redo brings it again.
TEST(SessionTracks, PropagateCarriesACorrectionAlongTheTrackInOneUndoStep) {
  TrackFixture fx("propagate");
  Session& s = *fx.session;
  ASSERT_EQ(s.tracks().size(), 2U);
  EXPECT_EQ(s.tracks()[1].persons.size(), TrackFixture::kFrames);
  const JointPositions want0 = openBody().forward(fx.truth.at({0, 0})).joints;
  ASSERT_TRUE(s.moveJoint(fx.key(0, 0), 18, want0.row(18).transpose()));
  ASSERT_TRUE(s.moveJoint(fx.key(0, 0), 20, want0.row(20).transpose()));
  s.waitIdle();
  std::vector<double> before;
  for (std::size_t f = 0; f < TrackFixture::kFrames; ++f) before.push_back(fx.armError(f, 0));
  const double other = fx.armError(3, 1);
  EXPECT_EQ(s.propagate(fx.key(0, 0), 4), 4);
  EXPECT_EQ(s.history().size(), 3U) << "one step for the propagation";
  s.waitIdle();
  for (std::size_t f = 1; f <= 4; ++f) {
    EXPECT_LT(fx.armError(f, 0), 0.3 * before[f]) << "frame " << f;
    EXPECT_EQ(fx.of(f, 0).propagated_from, 0);
    EXPECT_TRUE(fx.of(f, 0).user_set[20]);
  }
  EXPECT_EQ(fx.armError(5, 0), before[5]) << "beyond the count";
  EXPECT_EQ(fx.of(5, 0).propagated_from, -1);
  EXPECT_EQ(fx.armError(3, 1), other) << "another track";
  EXPECT_EQ(s.tracks()[0].propagated, 4);
  ASSERT_TRUE(s.undo());
  for (std::size_t f = 1; f <= 4; ++f) {
    EXPECT_EQ(fx.armError(f, 0), before[f]) << "undone, frame " << f;
    EXPECT_EQ(fx.of(f, 0).userSetCount(), 0);
  }
  ASSERT_TRUE(s.redo());
  s.waitIdle();
  for (std::size_t f = 1; f <= 4; ++f) EXPECT_LT(fx.armError(f, 0), 0.3 * before[f]);
  // Backwards from frame 3 of the other track (whose person there has id 5).
  ASSERT_TRUE(s.moveJoint(fx.key(3, 1), 20,
                          openBody().forward(fx.truth.at({3, 1})).joints.row(20).transpose()));
  EXPECT_EQ(s.propagate(fx.key(3, 1), -10), 3) << "frames 2, 1, 0";
  EXPECT_EQ(s.propagate(fx.key(4, 1), 1), 0) << "nothing corrected there";
}

// Two keyframes corrected by hand; the frames between them take the interpolated arm and are
// refitted to their points.
TEST(SessionTracks, KeyframesInterpolateTheFramesBetween) {
  TrackFixture fx("keyframes");
  Session& s = *fx.session;
  for (std::size_t f : {std::size_t{0}, std::size_t{5}}) {
    const JointPositions want = openBody().forward(fx.truth.at({f, 0})).joints;
    for (int j : {18, 20}) ASSERT_TRUE(s.moveJoint(fx.key(f, 0), j, want.row(j).transpose()));
    ASSERT_TRUE(s.setKeyframe(fx.key(f, 0), true));
  }
  EXPECT_FALSE(s.setKeyframe(fx.key(5, 0), true)) << "already one";
  s.waitIdle();
  std::vector<double> before;
  for (std::size_t f = 0; f < TrackFixture::kFrames; ++f) before.push_back(fx.armError(f, 0));
  const std::size_t steps = s.history().size();
  EXPECT_EQ(s.interpolateKeyframes(fx.key(2, 0)), 4);
  EXPECT_EQ(s.history().size(), steps + 1);
  s.waitIdle();
  for (std::size_t f = 1; f <= 4; ++f) {
    EXPECT_LT(fx.armError(f, 0), 0.3 * before[f]) << "frame " << f;
    EXPECT_EQ(fx.of(f, 0).propagated_from, 0);
  }
  EXPECT_EQ(s.tracks()[0].keyframes, 2);
  ASSERT_TRUE(s.undo());
  for (std::size_t f = 1; f <= 4; ++f) EXPECT_EQ(fx.armError(f, 0), before[f]);
  EXPECT_EQ(s.interpolateKeyframes(fx.key(2, 1)), 0) << "no keyframes on track 1";
}

// Smoothing a track (Track > Smooth's steps as the window runs them, and in one call): one undo
// step; the frames without corrections, fitted to their points, lose much of the arm error the
// engine made in every frame; the corrected frame keeps its body; the other track is untouched; a
// person edited while the fits ran keeps the edit. (Track 1: track 0's person sits on a chair,
// and the fit pulls a body towards the chair's points, docs/accuracy.md#sequences.)
TEST(SessionTracks, SmoothTrackRefinesTheBodiesOverTimeInOneUndoStep) {
  TrackFixture fx("smooth", true);
  Session& s = *fx.session;
  const JointPositions want0 = openBody().forward(fx.truth.at({0, 1})).joints;
  ASSERT_TRUE(s.moveJoint(fx.key(0, 1), 20, want0.row(20).transpose()));
  s.waitIdle();
  const StudioPerson corrected = fx.of(0, 1);
  double before = 0, arm_before = 0;
  for (std::size_t f = 1; f < TrackFixture::kFrames; ++f) {
    before += fx.error(f, 1);
    arm_before += fx.armError(f, 1);
  }
  const BodyParams other = fx.of(2, 0).result.params;
  const std::size_t steps = s.history().size();
  std::optional<TrackSmoothing> work = s.prepareSmoothing(fx.key(2, 1));
  ASSERT_TRUE(work.has_value());
  EXPECT_EQ(work->changed.size(), 5U) << "every frame but the corrected one";
  refineSmoothing(*work, openBody(), {});
  EXPECT_EQ(s.history().size(), steps) << "nothing applied yet";
  EXPECT_EQ(s.applySmoothing(*work), 5);
  EXPECT_EQ(s.history().size(), steps + 1);
  double after = 0, arm_after = 0;
  for (std::size_t f = 1; f < TrackFixture::kFrames; ++f) {
    after += fx.error(f, 1);
    arm_after += fx.armError(f, 1);
    EXPECT_TRUE(sameParams(fx.of(f, 1).reference, fx.of(f, 1).result.params));
    EXPECT_TRUE(fx.of(f, 1).edited);
  }
  std::printf("the 5 frames' joints from the truth: %.1f mm before, %.1f after (arm %.1f, %.1f)\n",
              1e3 * before / 5, 1e3 * after / 5, 1e3 * arm_before / 5, 1e3 * arm_after / 5);
  EXPECT_LT(arm_after, 0.75 * arm_before);  // the arm comes right (86 -> 55 mm)
  EXPECT_LT(after, 1.1 * before);           // the whole body no worse than 10% (18 -> 19 mm)
  EXPECT_TRUE(sameParams(fx.of(0, 1).result.params, corrected.result.params));
  EXPECT_TRUE(sameParams(fx.of(2, 0).result.params, other));
  ASSERT_TRUE(s.undo());
  double undone = 0;
  for (std::size_t f = 1; f < TrackFixture::kFrames; ++f) undone += fx.error(f, 1);
  EXPECT_DOUBLE_EQ(undone, before);
  ASSERT_TRUE(s.redo());
  double redone = 0;
  for (std::size_t f = 1; f < TrackFixture::kFrames; ++f) redone += fx.error(f, 1);
  EXPECT_DOUBLE_EQ(redone, after);
  // A result prepared before an edit leaves the edited person alone; one call does it all.
  ASSERT_TRUE(s.undo());
  work = s.prepareSmoothing(fx.key(2, 1));
  ASSERT_TRUE(work.has_value());
  refineSmoothing(*work, openBody(), {});
  const JointPositions want4 = openBody().forward(fx.truth.at({4, 1})).joints;
  ASSERT_TRUE(s.moveJoint(fx.key(4, 1), 20, want4.row(20).transpose()));
  s.waitIdle();
  const BodyParams edited = fx.of(4, 1).result.params;
  EXPECT_EQ(s.applySmoothing(*work), 4);
  EXPECT_TRUE(sameParams(fx.of(4, 1).result.params, edited));
  ASSERT_TRUE(s.undo());
  EXPECT_EQ(s.smoothTrack(fx.key(2, 1)), 4) << "the frames without corrections";
}

// Merge, split and delete whole tracks, each one undo step; the project saves the track ids,
// keyframes, propagation marks and locked shapes (version 2), and version 1 projects still open.
TEST(SessionTracks, MergeSplitDeleteLockAndTheProject) {
  TrackFixture fx("merge");
  Session& s = *fx.session;
  EXPECT_EQ(s.splitTrack(fx.key(0, 1)), -1) << "at its first frame: nothing to split";
  const int split = s.splitTrack(fx.key(3, 1));
  EXPECT_EQ(split, 2);
  ASSERT_EQ(s.tracks().size(), 3U);
  EXPECT_EQ(s.track(fx.key(2, 1))->persons.size(), 3U);
  EXPECT_EQ(s.track({4, 1})->id, 2);
  std::string why;
  EXPECT_FALSE(s.mergeTracks(fx.key(0, 0), {4, 1}, &why)) << "both in every frame";
  EXPECT_NE(why.find("both have a person in frame"), std::string::npos) << why;
  ASSERT_TRUE(s.mergeTracks(fx.key(0, 1), {4, 1}, &why)) << why;
  EXPECT_EQ(s.tracks().size(), 2U);
  EXPECT_EQ(s.track({4, 1})->id, 1);
  ASSERT_TRUE(s.undo());
  EXPECT_EQ(s.track({4, 1})->id, 2) << "merge undone";
  ASSERT_TRUE(s.undo());
  EXPECT_EQ(s.track({4, 1})->id, 1) << "split undone";
  EXPECT_FALSE(s.undo());
  ASSERT_TRUE(s.redo());
  EXPECT_EQ(s.deleteTrack(fx.key(0, 0)), 6);
  for (std::size_t f = 0; f < TrackFixture::kFrames; ++f) EXPECT_TRUE(fx.of(f, 0).deleted);
  ASSERT_TRUE(s.undo());
  for (std::size_t f = 0; f < TrackFixture::kFrames; ++f) EXPECT_FALSE(fx.of(f, 0).deleted);

  // Lock the shape of track 0 at frame 2's betas (made different first).
  StudioPerson& p2 = const_cast<StudioPerson&>(fx.of(2, 0));
  p2.result.params.betas(0) += 1.0;
  EXPECT_EQ(s.lockShape(fx.key(2, 0)), 6);
  s.waitIdle();
  EXPECT_TRUE(s.track(fx.key(0, 0))->shape_locked);
  for (std::size_t f = 0; f < TrackFixture::kFrames; ++f)
    EXPECT_NEAR(fx.of(f, 0).result.params.betas(0), p2.result.params.betas(0), 1e-6) << f;
  ASSERT_TRUE(
      s.moveJoint(fx.key(1, 0), 20,
                  fx.of(1, 0).result.joints.row(20).transpose() + Eigen::Vector3d(0, 0, 0.2)));
  s.waitIdle();
  EXPECT_NEAR(fx.of(1, 0).result.params.betas(0), p2.result.params.betas(0), 0.01)
      << "a refit keeps a locked shape";
  ASSERT_TRUE(s.setKeyframe(fx.key(1, 0), true));
  ASSERT_TRUE(s.moveJoint(fx.key(1, 0), 18, fx.of(1, 0).result.joints.row(18).transpose()));
  EXPECT_EQ(s.propagate(fx.key(1, 0), 1), 1);
  s.waitIdle();

  // The project holds it all; a fresh document reads it back.
  const fs::path project = fx.dir / "project.json";
  fx.doc->saveProject(project);
  const nlohmann::json j = readJsonFile(project);
  EXPECT_EQ(j.at("version"), 2);
  auto doc2 = std::make_shared<Document>(
      std::make_shared<const BodyModel>(openBody()),
      std::make_shared<const PosePrior>(test::shippedPosePrior()), fx.doc->options());
  doc2->loadProject(project);
  const StudioFrame f1 = doc2->loadFrame(1), f2 = doc2->loadFrame(2), f4 = doc2->loadFrame(4);
  auto ofTrack = [](const StudioFrame& f, int track) {
    for (const StudioPerson& p : f.persons)
      if (p.result.track_id == track) return p;
    throw std::runtime_error("no such track");
  };
  EXPECT_TRUE(ofTrack(f1, 0).keyframe);
  EXPECT_TRUE(ofTrack(f1, 0).shape_locked);
  EXPECT_EQ(ofTrack(f2, 0).propagated_from, 1);
  EXPECT_EQ(ofTrack(f4, 2).result.id, 1) << "the split, saved";

  // A version 1 project (no track keys): the persons keep the results' track ids.
  nlohmann::json v1 = j;
  v1["version"] = 1;
  for (auto& frame : v1.at("frames"))
    for (auto& person : frame.at("persons"))
      for (const char* k : {"track_id", "keyframe", "propagated_from", "shape_locked"})
        person.erase(k);
  writeJsonFile(fx.dir / "v1.json", v1);
  doc2->loadProject(fx.dir / "v1.json");
  const StudioFrame g4 = doc2->loadFrame(4);
  EXPECT_EQ(ofTrack(g4, 1).result.id, 1) << "the results' track";
  EXPECT_FALSE(ofTrack(g4, 1).keyframe);
  // A bad track key names the field.
  nlohmann::json bad = j;
  bad["frames"][0]["persons"][0]["track_id"] = "four";
  writeJsonFile(fx.dir / "bad.json", bad);
  try {
    doc2->loadProject(fx.dir / "bad.json");
    ADD_FAILURE() << "a string track_id was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("track_id"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace hmr::studio

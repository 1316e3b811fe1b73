// Sequences (hmr/scene/track.h): the assignment against brute force, tracks through a crossing
// and a short occlusion, identity counts worked out by hand, the turn-round of a body walking
// backwards, track shape, and the result JSON's track fields.
#include "hmr/scene/track.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cstdio>
#include <map>
#include <nlohmann/json.hpp>
#include <numbers>
#include <numeric>
#include <random>
#include <set>

#include "hmr/body/rotation.h"
#include "hmr/core/error.h"
#include "hmr/io/json_file.h"
#include "hmr/io/npy.h"
#include "hmr/scene/batch.h"
#include "hmr/scene/track_export.h"
#include "hmr/sim/bvh.h"
#include "shared_assets.h"
#include "test_util.h"

namespace hmr {
namespace {

using test::openBody;

// The cheapest assignment by trying every permutation (rows <= columns).
double bruteForce(const Eigen::MatrixXd& c) {
  std::vector<int> cols(static_cast<std::size_t>(c.cols()));
  std::iota(cols.begin(), cols.end(), 0);
  double best = 1e300;
  do {
    double s = 0;
    for (Eigen::Index r = 0; r < c.rows(); ++r) s += c(r, cols[static_cast<std::size_t>(r)]);
    best = std::min(best, s);
  } while (std::next_permutation(cols.begin(), cols.end()));
  return best;
}

TEST(Track, HungarianFindsTheCheapestAssignment) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(0, 10);
  for (int trial = 0; trial < 30; ++trial) {
    const Eigen::Index rows = 1 + trial % 4, cols = rows + trial % 3;
    Eigen::MatrixXd c(rows, cols);
    for (Eigen::Index i = 0; i < rows; ++i)
      for (Eigen::Index j = 0; j < cols; ++j) c(i, j) = u(rng);
    const std::vector<int> a = hungarianAssignment(c);
    double s = 0;
    std::vector<int> used;
    for (Eigen::Index i = 0; i < rows; ++i) {
      ASSERT_GE(a[static_cast<std::size_t>(i)], 0);
      s += c(i, a[static_cast<std::size_t>(i)]);
      used.push_back(a[static_cast<std::size_t>(i)]);
    }
    std::sort(used.begin(), used.end());
    EXPECT_EQ(std::unique(used.begin(), used.end()), used.end());
    EXPECT_NEAR(s, bruteForce(c), 1e-9) << c;
    // More rows than columns: the transpose's answer.
    const std::vector<int> t = hungarianAssignment(c.transpose());
    int assigned = 0;
    for (const int x : t) assigned += x >= 0 ? 1 : 0;
    EXPECT_EQ(assigned, rows);
  }
  // Forbidden pairs are never taken, even when that leaves a row without a column.
  Eigen::MatrixXd c(2, 2);
  c << 1, kNoAssignment, 2, kNoAssignment;
  const std::vector<int> a = hungarianAssignment(c);
  EXPECT_EQ(a[0] + a[1], -1);  // one row takes column 0, the other none
  EXPECT_TRUE(a[0] == -1 || a[1] == -1);
}

PersonResult personAt(int id, const Eigen::Vector2d& xy, double height = 1.7) {
  PersonResult p;
  p.id = id;
  p.reconstructed = true;
  p.box.center = Eigen::Vector3d(xy.x(), xy.y(), 0);
  p.box.size = Eigen::Vector3d(0.6, 0.5, height);
  p.num_points = 200;
  p.person_score = 0.9;
  return p;
}

// Two people cross at 1.4 m/s in an X (their paths meet at frame 10); the second is hidden for
// frames 14-16. Persons are listed in a shuffled order, so a per-frame index is no id.
std::vector<FrameResult> crossing(bool occlusion) {
  std::vector<FrameResult> frames(25);
  std::mt19937_64 rng(5);
  for (int f = 0; f < 25; ++f) {
    const double t = (f - 10) * 0.1;
    std::vector<PersonResult> ps{personAt(1, {1.4 * t, 1.4 * t + 8}, 1.8),
                                 personAt(2, {-1.4 * t, 1.4 * t + 8}, 1.6)};
    if (occlusion && f >= 14 && f <= 16) ps.pop_back();
    if (rng() % 2 == 0) std::reverse(ps.begin(), ps.end());
    frames[static_cast<std::size_t>(f)].persons = ps;
  }
  return frames;
}

TEST(Track, PeopleKeepTheirTrackThroughACrossingAndAnOcclusion) {
  std::vector<FrameResult> frames = crossing(true);
  const std::vector<Track> tracks = linkTracks(frames, TrackOptions{});
  ASSERT_EQ(tracks.size(), 2u);
  std::map<int, std::set<int>> tracks_of;  // person (by its per-frame id) -> track ids
  for (const FrameResult& f : frames)
    for (const PersonResult& p : f.persons) tracks_of[p.id].insert(p.track_id);
  EXPECT_EQ(tracks_of[1].size(), 1u);
  EXPECT_EQ(tracks_of[2].size(), 1u);
  EXPECT_NE(*tracks_of[1].begin(), *tracks_of[2].begin());
  const Track& second = tracks[0].frames.size() == 25 ? tracks[1] : tracks[0];
  EXPECT_EQ(second.frames.size(), 22u);
  EXPECT_EQ(second.misses, 3);
  // With a filter that cannot predict (no velocity: a gate too small for the occlusion's
  // travel), the hidden person comes back as a new track.
  TrackOptions tight;
  tight.gate_m = 0.05;
  tight.acceleration_sigma = 0.01;
  tight.max_misses = 1;
  std::vector<FrameResult> again = crossing(true);
  EXPECT_GT(linkTracks(again, tight).size(), 2u);
}

// Truth for crossing(): the same people with ids 7 and 9 and their boxes.
std::vector<std::vector<PersonAnnotation>> crossingTruth() {
  std::vector<std::vector<PersonAnnotation>> truth(25);
  for (int f = 0; f < 25; ++f) {
    const double t = (f - 10) * 0.1;
    for (const auto& [id, xy] : {std::pair{7, Eigen::Vector2d(1.4 * t, 1.4 * t + 8)},
                                 std::pair{9, Eigen::Vector2d(-1.4 * t, 1.4 * t + 8)}}) {
      PersonAnnotation a;
      a.id = id;
      a.box = Box3{Eigen::Vector3d(xy.x(), xy.y(), 0), Eigen::Vector3d(0.6, 0.5, 1.7), 0};
      a.num_points = 200;
      truth[static_cast<std::size_t>(f)].push_back(a);
    }
  }
  return truth;
}

TEST(Track, IdentityCountsAgainstTheTruth) {
  std::vector<FrameResult> frames = crossing(true);
  linkTracks(frames, TrackOptions{});
  const auto truth = crossingTruth();
  TrackEvaluation e = evaluateTracks(frames, truth, openBody());
  EXPECT_EQ(e.truth, 50);
  EXPECT_EQ(e.matches, 47);
  EXPECT_EQ(e.misses, 3);
  EXPECT_EQ(e.false_positives, 0);
  EXPECT_EQ(e.id_switches, 0);
  EXPECT_EQ(e.fragmentations, 1);  // the occluded person: tracked, lost, tracked again
  EXPECT_EQ(e.idtp, 47);
  EXPECT_NEAR(e.mota(), 1 - 3.0 / 50, 1e-12);
  EXPECT_NEAR(e.idf1(), 2.0 * 47 / (2 * 47 + 0 + 3), 1e-12);
  // Swap the track ids from frame 20 on (the two 2.8 m apart): one switch per person, and
  // IDF1 keeps the longer parts.
  for (std::size_t f = 20; f < frames.size(); ++f)
    for (PersonResult& p : frames[f].persons) p.track_id = 3 - p.track_id;
  e = evaluateTracks(frames, truth, openBody());
  EXPECT_EQ(e.id_switches, 2);
  EXPECT_EQ(e.idtp, 20 + 17);  // frames 0-19 of both, less the 3 hidden (later: 5 each)
  EXPECT_EQ(e.predicted_tracks, 2);
}

TEST(Track, ABodyWalkingBackwardsIsTurnedRound) {
  const BodyModel& model = openBody();
  std::vector<FrameResult> frames(12);
  const double heading = 0.3;
  for (int f = 0; f < 12; ++f) {
    const Eigen::Vector2d xy =
        Eigen::Vector2d(5, 2) +
        1.3 * f * 0.1 * Eigen::Vector2d(std::cos(heading), std::sin(heading));
    PersonResult p = personAt(1, xy);
    // Facing its direction of travel, except frames 4 and 7, which face backwards.
    const double h = (f == 4 || f == 7) ? heading + std::numbers::pi : heading;
    p.params.pose.row(0) = matrixToAxisAngle(worldFromModelRotation(h)).transpose();
    p.params.transl = Eigen::Vector3d(xy.x(), xy.y(), 1.0);
    const BodyOutput out = model.forward(p.params);
    p.joints = out.joints;
    frames[static_cast<std::size_t>(f)].persons = {p};
  }
  TrackOptions o;
  o.temporal = true;
  const std::vector<Track> tracks = trackSequence(frames, model, o);
  ASSERT_EQ(tracks.size(), 1u);
  for (int f = 0; f < 12; ++f) {
    const PersonResult& p = frames[static_cast<std::size_t>(f)].persons[0];
    const Eigen::Vector3d facing = axisAngleToMatrix(p.params.pose.row(0).transpose()).col(2);
    EXPECT_GT(facing.head<2>().dot(Eigen::Vector2d(std::cos(heading), std::sin(heading))), 0.99)
        << "frame " << f;
    // The engine's body stays beside the refined one.
    ASSERT_TRUE(p.frame_params.has_value());
  }
  // Standing still, nothing says which way is forward: without pose smoothing the flipped frames
  // keep their heading; with it they take their neighbours'.
  for (FrameResult& f : frames) {
    PersonResult& p = f.persons[0];
    p.box.center.head<2>() = Eigen::Vector2d(5, 2);
    p.frame_params->transl = Eigen::Vector3d(5, 2, 1);
  }
  const auto facing4 = [&] {
    const Eigen::Vector3d f4 =
        axisAngleToMatrix(frames[4].persons[0].params.pose.row(0).transpose()).col(2);
    return f4.head<2>().dot(Eigen::Vector2d(std::cos(heading), std::sin(heading)));
  };
  o.pose_smoothing = 0;
  trackSequence(frames, model, o);
  EXPECT_LT(facing4(), -0.99);
  o.pose_smoothing = TrackOptions().pose_smoothing;
  trackSequence(frames, model, o);
  EXPECT_GT(facing4(), 0.99);
}

// A person walking at 1.3 m/s along `heading` from (6, 1), 10 frames a second: frame f's ground
// position and body (hips, knees and shoulders swinging with an 11-frame gait).
Eigen::Vector2d walkerAt(int f, double heading) {
  return Eigen::Vector2d(6, 1) +
         1.3 * f * 0.1 * Eigen::Vector2d(std::cos(heading), std::sin(heading));
}
BodyParams walkerBody(const BodyModel& model, int f, double heading) {
  const Eigen::Vector2d xy = walkerAt(f, heading);
  BodyParams b;
  b.betas = Eigen::VectorXd::Zero(model.numBetas());
  b.pose.row(0) = matrixToAxisAngle(worldFromModelRotation(heading)).transpose();
  const double swing = 0.45 * std::sin(2 * std::numbers::pi * f / 11.0);
  b.pose(1, 0) = swing;  // hips
  b.pose(2, 0) = -swing;
  b.pose(4, 0) = 0.3 + 0.3 * std::sin(2 * std::numbers::pi * f / 11.0 + 1);  // knees
  b.pose(5, 0) = 0.3 - 0.3 * std::sin(2 * std::numbers::pi * f / 11.0 + 1);
  b.pose(16, 0) = -0.6 * swing;  // shoulders
  b.pose(17, 0) = 0.6 * swing;
  b.transl = Eigen::Vector3d(xy.x(), xy.y(), 1.0);
  return b;
}

// A person walks 30 frames with swinging legs and arms; every frame's engine body has its
// joint rotations off by 0.05 rad per axis and its path by 2 cm, and frame 12 is a whole-body
// flip. The pose smoothing (joints and mesh smoothed along the track, MeshIK per frame) must cut
// the joint error well below the noise and the acceleration error to under a third; without
// pose smoothing the flip is turned round but the jitter stays.
TEST(Track, PoseSmoothingRemovesJitterAndAFlip) {
  const BodyModel& model = openBody();
  constexpr int kFrames = 30;
  const double heading = 0.3;
  std::mt19937_64 rng(11);
  std::normal_distribution<double> noise(0, 1);
  std::vector<JointPositions> clean;
  std::vector<FrameResult> frames(kFrames);
  for (int f = 0; f < kFrames; ++f) {
    const Eigen::Vector2d xy = walkerAt(f, heading);
    const BodyParams b = walkerBody(model, f, heading);
    clean.push_back(model.forward(b).joints);
    BodyParams seen = b;
    for (int j = 1; j < kNumJoints; ++j)
      for (int a = 0; a < 3; ++a) seen.pose(j, a) += 0.05 * noise(rng);
    for (int a = 0; a < 3; ++a) seen.transl(a) += 0.02 * noise(rng);
    if (f == 12)
      seen.pose.row(0) =
          matrixToAxisAngle(worldFromModelRotation(heading + std::numbers::pi)).transpose();
    PersonResult p = personAt(1, xy);
    p.params = seen;
    p.joints = model.forward(seen).joints;
    frames[static_cast<std::size_t>(f)].persons = {p};
  }
  // Mean joint error and acceleration error (m, m/frame^2) against the clean motion.
  const auto errors = [&](const std::vector<FrameResult>& fr) {
    double e = 0, acc = 0;
    for (int f = 0; f < kFrames; ++f)
      e += (fr[static_cast<std::size_t>(f)].persons[0].joints - clean[static_cast<std::size_t>(f)])
               .rowwise()
               .norm()
               .mean();
    for (int f = 1; f + 1 < kFrames; ++f) {
      const auto at = [&](int g) {
        return (fr[static_cast<std::size_t>(g)].persons[0].joints -
                clean[static_cast<std::size_t>(g)])
            .eval();
      };
      acc += (at(f - 1) - 2 * at(f) + at(f + 1)).rowwise().norm().mean();
    }
    return std::pair(e / kFrames, acc / (kFrames - 2));
  };
  const auto [engine_error, engine_accel] = errors(frames);
  TrackOptions o;
  o.temporal = true;
  o.pose_smoothing = 0;
  trackSequence(frames, model, o);
  const auto [turned_error, turned_accel] = errors(frames);
  o.pose_smoothing = TrackOptions().pose_smoothing;
  trackSequence(frames, model, o);
  const auto [smooth_error, smooth_accel] = errors(frames);
  std::printf(
      "joint error engine %.1f, turned round %.1f, smoothed %.1f mm; accel %.1f, %.1f, "
      "%.1f mm/frame^2\n",
      1e3 * engine_error, 1e3 * turned_error, 1e3 * smooth_error, 1e3 * engine_accel,
      1e3 * turned_accel, 1e3 * smooth_accel);
  EXPECT_LT(turned_error, 0.9 * engine_error);  // the flip
  EXPECT_GT(turned_accel, 0.5 * engine_accel);  // the jitter stays
  EXPECT_LT(smooth_error, 0.7 * turned_error);
  EXPECT_LT(smooth_accel, turned_accel / 3);
}

// A person walks 12 frames and every frame's engine body holds the right arm out 0.6 rad too
// far (an error the network makes in every frame, which no smoothing removes). Given the
// points of each frame (the true body's surface), the refinement's fit to them brings the arm
// back; a frame without points keeps the smoothed body; fit_joint_weight 0 fits nothing.
TEST(Track, TheFitToThePointsCorrectsWhatEveryFrameGetsWrong) {
  const BodyModel& model = openBody();
  constexpr int kFrames = 12;
  const double heading = 0.3;
  std::vector<JointPositions> clean;
  std::vector<FrameResult> frames(kFrames);
  TrackPoints points;
  points.prior = &test::shippedPosePrior();
  points.points.resize(kFrames);
  for (int f = 0; f < kFrames; ++f) {
    const Eigen::Vector2d xy = walkerAt(f, heading);
    const BodyParams b = walkerBody(model, f, heading);
    const BodyOutput truth = model.forward(b);
    clean.push_back(truth.joints);
    std::vector<Eigen::Vector3f> surface;  // every 8th vertex: ~800 points
    for (Eigen::Index v = 0; v < truth.vertices.rows(); v += 8)
      surface.push_back(truth.vertices.row(v).transpose().cast<float>());
    if (f != 5) points.points[static_cast<std::size_t>(f)] = {surface};
    BodyParams seen = b;
    seen.pose(17, 2) += 0.6;  // the right shoulder
    PersonResult p = personAt(1, xy);
    p.params = seen;
    p.joints = model.forward(seen).joints;
    frames[static_cast<std::size_t>(f)].persons = {p};
  }
  // Mean error of the right arm's joints (shoulder, elbow, wrist, hand), m, per frame.
  const auto armError = [&](const std::vector<FrameResult>& fr, int f) {
    double e = 0;
    for (const int j : {17, 19, 21, 23})
      e += (fr[static_cast<std::size_t>(f)].persons[0].joints.row(j) -
            clean[static_cast<std::size_t>(f)].row(j))
               .norm();
    return e / 4;
  };
  const auto meanArmError = [&](const std::vector<FrameResult>& fr) {
    double e = 0;
    for (int f = 0; f < kFrames; ++f)
      if (f != 5) e += armError(fr, f);
    return e / (kFrames - 1);
  };
  const double engine = meanArmError(frames);
  TrackOptions o;
  o.temporal = true;
  std::vector<FrameResult> smoothed = frames;
  const std::vector<Track> tracks = trackSequence(smoothed, model, o);
  ASSERT_EQ(tracks.size(), 1u);
  TrackOptions link = o;  // the tracks alone: the stage again from the engine's bodies
  link.temporal = false;
  std::vector<FrameResult> fitted = frames;
  trackSequence(fitted, model, link);
  refineTemporal(fitted, tracks, model, o, &points);
  std::vector<FrameResult> unfitted = frames;
  trackSequence(unfitted, model, link);
  o.fit_joint_weight = 0;
  refineTemporal(unfitted, tracks, model, o, &points);
  std::printf("right arm error: engine %.1f, smoothed %.1f, fitted to the points %.1f mm\n",
              1e3 * engine, 1e3 * meanArmError(smoothed), 1e3 * meanArmError(fitted));
  EXPECT_GT(engine, 0.15);
  EXPECT_GT(meanArmError(smoothed), 0.8 * engine);  // smoothing cannot see it
  EXPECT_LT(meanArmError(fitted), 0.3 * engine);
  EXPECT_NEAR(armError(fitted, 5), armError(smoothed, 5), 1e-9);  // no points: not fitted
  EXPECT_NEAR(meanArmError(unfitted), meanArmError(smoothed), 1e-9);
  // The engine's own body stays beside the refined one.
  ASSERT_TRUE(fitted[3].persons[0].frame_params.has_value());
  EXPECT_NEAR(fitted[3].persons[0].frame_params->pose(17, 2),
              frames[3].persons[0].params.pose(17, 2), 1e-12);
}

TEST(Track, OneShapePerTrackAndTheResultJsonKeepsTheEnginesBody) {
  const BodyModel& model = openBody();
  std::vector<FrameResult> frames(5);
  for (int f = 0; f < 5; ++f) {
    PersonResult p = personAt(1, {3 + 0.1 * f, 0});
    p.params.betas = Eigen::VectorXd::Constant(model.numBetas(), 0.1 * f);
    p.params.betas(0) = f == 2 ? 5.0 : 1.0;  // one frame far off: the median ignores it
    frames[static_cast<std::size_t>(f)].persons = {p};
  }
  TrackOptions o;
  o.shape = true;
  const std::vector<Track> tracks = trackSequence(frames, model, o);
  ASSERT_EQ(tracks.size(), 1u);
  EXPECT_DOUBLE_EQ(tracks[0].betas(0), 1.0);
  EXPECT_DOUBLE_EQ(tracks[0].betas(1), 0.2);
  EXPECT_GT(tracks[0].betas_spread, 1.0);
  for (const FrameResult& f : frames) EXPECT_EQ(f.persons[0].params.betas, tracks[0].betas);
  // Through the result JSON: the track id and the engine's own betas come back, and running the
  // stage again starts from the engine's bodies (the same shape, not a shape of shapes).
  FrameResult r = frames[2];
  r.id = "seq/frame_2";
  r.origin = Eigen::Vector3d(100, 200, 3);
  const FrameResult back = frameResultFromJson(frameResultToJson(r), "test");
  ASSERT_EQ(back.persons.size(), 1u);
  EXPECT_EQ(back.persons[0].track_id, tracks[0].id);
  ASSERT_TRUE(back.persons[0].frame_params.has_value());
  EXPECT_DOUBLE_EQ(back.persons[0].frame_params->betas(0), 5.0);
  EXPECT_TRUE(back.persons[0].frame_params->transl.isApprox(r.persons[0].frame_params->transl));
  frames[2] = back;
  const std::vector<Track> again = trackSequence(frames, model, o);
  EXPECT_DOUBLE_EQ(again[0].betas(0), 1.0);
  EXPECT_NEAR(again[0].betas_spread, tracks[0].betas_spread, 1e-12);
  // A bad track id is an error naming the key.
  nlohmann::json j = frameResultToJson(r);
  j["persons"][0]["track_id"] = "three";
  try {
    frameResultFromJson(j, "bad.json");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("track_id"), std::string::npos) << e.what();
  }
}

TEST(Track, OptionsFromJsonAreChecked) {
  const TrackOptions o =
      trackOptionsFromJson(nlohmann::json{{"gate_m", 2.0}, {"temporal", true}}, "t.json");
  EXPECT_EQ(o.gate_m, 2.0);
  EXPECT_TRUE(o.temporal);
  EXPECT_EQ(trackOptionsFromJson(toJson(o), "t.json"), o);
  EXPECT_THROW(trackOptionsFromJson(nlohmann::json{{"gate_m", -1}}, "t.json"), InputError);
  EXPECT_THROW(trackOptionsFromJson(nlohmann::json{{"fit_joint_weight", -0.1}}, "t.json"),
               InputError);
  EXPECT_THROW(trackOptionsFromJson(nlohmann::json{{"gait", 1}}, "t.json"), InputError);
  EXPECT_EQ(sequenceOf("a/b/frame_1"), "a/b");
  EXPECT_EQ(sequenceOf("frame_1"), "");
}

// hmr export-tracks' files: the AMASS npz read back (poses, trans, betas, framerate) and the
// BVH read back by the project's BVH reader to 1e-4 rad, with a missed frame filled in.
TEST(TrackExport, AmassNpzAndBvhReadBack) {
  const BodyModel& model = openBody();
  test::TempDir dir;
  std::vector<FrameResult> frames(6);
  std::mt19937_64 rng(9);
  std::normal_distribution<double> n(0, 0.4);
  for (int f = 0; f < 6; ++f) {
    FrameResult& r = frames[static_cast<std::size_t>(f)];
    r.id = fmt::format("frame_{}", f);
    r.origin = Eigen::Vector3d(1000, 2000, 5);
    if (f == 3) continue;  // missed: filled in by the export
    PersonResult p = personAt(1, {4 + 0.13 * f, 1});
    for (int j = 0; j < kNumJoints; ++j)
      for (int c = 0; c < 3; ++c) p.params.pose(j, c) = n(rng);
    p.params.transl = Eigen::Vector3d(4 + 0.13 * f, 1, 0.9);
    p.params.betas = Eigen::VectorXd::Constant(model.numBetas(), 0.3);
    p.joints = model.forward(p.params).joints;
    r.persons = {p};
  }
  SequenceTracks st;
  st.tracks = linkTracks(frames, TrackOptions{});
  ASSERT_EQ(st.tracks.size(), 1u);
  for (const FrameResult& r : frames) {
    st.frame_ids.push_back(r.id);
    writeJsonFile(dir / (r.id + ".json"), frameResultToJson(r));
  }
  writeJsonFile(dir / "tracks.json", tracksToJson({st}));
  const std::vector<TrackMotion> motions = readTrackMotions(dir.path(), 20);
  ASSERT_EQ(motions.size(), 1u);
  const TrackMotion& m = motions[0];
  ASSERT_EQ(m.bodies.size(), 6u);
  EXPECT_FALSE(m.observed[3]);
  EXPECT_NEAR(m.bodies[3].transl.x(), 1000 + 4 + 0.13 * 3, 1e-9);  // file coordinates
  writeAmassNpz(dir / "t.npz", m);
  const NpzArchive npz = readNpz(dir / "t.npz", [](const std::string& k) { return k != "gender"; });
  EXPECT_EQ(npz.at("poses").shape, (std::vector<std::size_t>{6, 72}));
  EXPECT_EQ(npz.at("trans").shape, (std::vector<std::size_t>{6, 3}));
  EXPECT_EQ(npz.at("betas").shape,
            (std::vector<std::size_t>{static_cast<std::size_t>(model.numBetas())}));
  EXPECT_TRUE(npz.at("mocap_framerate").shape.empty());
  EXPECT_EQ(npz.at("mocap_framerate").values<double>()[0], 20);
  const std::vector<double> poses = npz.at("poses").values<double>();
  EXPECT_EQ(poses[72 * 2 + 3 * 5 + 1], frames[2].persons[0].params.pose(5, 1));
  EXPECT_NEAR(npz.at("betas").values<double>()[0], 0.3, 1e-12);
  // The gender entry is numpy's 0-d '<U7' (readers skip it by key, as for SMPL+H files).
  EXPECT_THROW(readNpz(dir / "t.npz"), InputError);
  // The BVH: every joint's rotation and the pelvis position, every frame.
  const BvhMotion bvh = parseBvh(trackBvh(m, model), "t.bvh");
  ASSERT_EQ(bvh.numFrames(), 6);
  EXPECT_NEAR(bvh.frame_time, 0.05, 1e-9);
  ASSERT_EQ(bvh.joints.size(), static_cast<std::size_t>(kNumJoints));
  const JointPositions rest = model.restJoints(m.betas);
  double worst = 0, worst_m = 0;
  std::vector<Eigen::Matrix3d> rot;
  std::vector<Eigen::Vector3d> pos;
  for (int f = 0; f < 6; ++f) {
    bvh.pose(f, rot, pos);
    const BodyParams& b = m.bodies[static_cast<std::size_t>(f)];
    for (int j = 0; j < kNumJoints; ++j) {
      const int k = bvh.find(kSmplJointNames[j]);
      ASSERT_GE(k, 0) << kSmplJointNames[j];
      const auto parent = bvh.joints[static_cast<std::size_t>(k)].parent;
      const Eigen::Matrix3d local =
          parent < 0 ? rot[static_cast<std::size_t>(k)]
                     : Eigen::Matrix3d(rot[static_cast<std::size_t>(parent)].transpose() *
                                       rot[static_cast<std::size_t>(k)]);
      worst = std::max(worst,
                       rotationAngleBetween(local, axisAngleToMatrix(b.pose.row(j).transpose())));
    }
    worst_m = std::max(worst_m, (pos[0] - (rest.row(0).transpose() + b.transl)).norm());
  }
  EXPECT_LT(worst, 1e-4);
  EXPECT_LT(worst_m, 1e-5);
  // A results folder without tracks.json says what writes it.
  std::filesystem::remove(dir / "tracks.json");
  try {
    readTrackMotions(dir.path());
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("tracks.json"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace hmr

#include "hmr/sim/synth.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "hmr/body/model_npz.h"
#include "hmr/core/error.h"
#include "hmr/io/json_file.h"
#include "hmr/io/point_cloud.h"
#include "shared_dirs.h"
#include "test_util.h"

namespace hmr {
namespace {

const BodyModel& openBody() {
  static const BodyModel m = loadBodyModel(HMR_TEST_MODEL);
  return m;
}

const MotionLibrary& motions() {
  static const MotionLibrary lib = MotionLibrary::load(test::sharedMotionsDir(), openBody());
  return lib;
}

std::map<std::string, std::string> filesOf(const std::filesystem::path& dir) {
  std::map<std::string, std::string> out;
  for (const auto& e : std::filesystem::recursive_directory_iterator(dir)) {
    if (e.is_regular_file())
      out[std::filesystem::relative(e.path(), dir).string()] = test::readText(e.path());
  }
  return out;
}

TEST(PersonDataset, SameSeedSameBytesWhateverTheThreads) {
  HMR_SKIP_WITHOUT_SHARED_MOTIONS();
  test::TempDir dir;
  const PoseSampler sampler(&motions(), 10);
  PersonDatasetOptions o;
  o.count = 40;
  o.shard_size = 16;
  o.seed = 9;
  Executor two(2), one(1);
  writePersonDataset(dir / "a", openBody(), sampler, builtinSensor("hdl64e"), o, Control{&two});
  writePersonDataset(dir / "b", openBody(), sampler, builtinSensor("hdl64e"), o, Control{&one});
  const auto a = filesOf(dir / "a"), b = filesOf(dir / "b");
  ASSERT_EQ(a.size(), b.size());
  EXPECT_GE(a.size(), 4u);  // index + at least 3 shards
  for (const auto& [name, bytes] : a) EXPECT_EQ(bytes, b.at(name)) << name;
  o.seed = 10;
  writePersonDataset(dir / "c", openBody(), sampler, builtinSensor("hdl64e"), o);
  EXPECT_NE(filesOf(dir / "c").at("index.json"), a.at("index.json"));
}

// Sample i depends only on (seed, i), not on --count, --shard-size or the synthesis blocks: a
// dataset of 70 samples in shards of 7 (5 threads: one block of 80) holds exactly the first 70
// samples of one of 80 in shards of 16 (1 thread: blocks of 64 and 16), in both splits.
TEST(PersonDataset, SampleDependsOnlyOnSeedAndIndexWhateverCountAndShardSize) {
  HMR_SKIP_WITHOUT_SHARED_MOTIONS();
  test::TempDir dir;
  const PoseSampler sampler(&motions(), 10);
  PersonDatasetOptions o;
  o.seed = 12;
  o.val_fraction = 0.3;
  o.count = 80;
  o.shard_size = 16;
  Executor one(1), five(5);
  writePersonDataset(dir / "a", openBody(), sampler, builtinSensor("hdl64e"), o, Control{&one});
  o.count = 70;
  o.shard_size = 7;
  writePersonDataset(dir / "b", openBody(), sampler, builtinSensor("hdl64e"), o, Control{&five});
  const PersonDataset a = PersonDataset::open(dir / "a"), b = PersonDataset::open(dir / "b");
  EXPECT_EQ(b.size("train") + b.size("val"), 70u);
  for (const std::string split : {"train", "val"}) {
    ASSERT_GT(b.size(split), 5u) << split;
    ASSERT_LE(b.size(split), a.size(split)) << split;
    for (std::size_t j = 0; j < b.size(split); ++j) {
      const PersonSample x = a.get(split, j), y = b.get(split, j);
      EXPECT_EQ(x.points, y.points) << split << " sample " << j;
      EXPECT_EQ(x.params.pose, y.params.pose) << split << " sample " << j;
      EXPECT_EQ(x.params.betas, y.params.betas) << split << " sample " << j;
      EXPECT_EQ(x.params.transl, y.params.transl) << split << " sample " << j;
    }
  }
}

TEST(PersonDataset, LoaderReturnsConsistentSamples) {
  HMR_SKIP_WITHOUT_SHARED_MOTIONS();
  test::TempDir dir;
  const PoseSampler sampler(&motions(), 10);
  PersonDatasetOptions o;
  o.count = 30;
  o.seed = 4;
  o.vertices = true;
  o.val_fraction = 0.3;
  o.person.noise = false;
  o.person.occluder_probability = 0;
  o.person.min_distance_m = 6;
  o.person.max_distance_m = 12;
  const DatasetSummary summary =
      writePersonDataset(dir.path(), openBody(), sampler, builtinSensor("hdl64e"), o);
  const PersonDataset data = PersonDataset::open(dir.path());
  EXPECT_EQ(data.size("train") + data.size("val"), 30u);
  EXPECT_EQ(static_cast<int>(data.size("val")), summary.val);
  EXPECT_GT(data.size("val"), 2u);
  EXPECT_EQ(data.sensor().name, "hdl64e");
  for (std::size_t i = 0; i < data.size("train"); ++i) {
    const PersonSample s = data.get("train", i);
    const BodyOutput out = openBody().forward(s.params);
    EXPECT_TRUE(out.joints.isApprox(s.joints, 1e-4));
    EXPECT_TRUE(out.vertices.isApprox(s.vertices, 1e-4));
    EXPECT_GE(s.distance, 6.0 - 1e-6);
    EXPECT_LE(s.distance, 12.0 + 1e-6);
    ASSERT_GT(s.points.size(), 20u) << "sample " << i;
    // Every return lies on the person (no noise, no occluders; a sitting person's chair returns
    // are part of the crop): within 4 cm of a mesh vertex (the mesh's edges are 1-4 cm long).
    for (std::size_t p = 0; s.activity != Activity::kSit && p < s.points.size(); p += 7) {
      const double d = (s.vertices.rowwise() - s.points[p].cast<double>().transpose())
                           .rowwise()
                           .norm()
                           .minCoeff();
      EXPECT_LT(d, 0.04);
    }
    // The sensor sees the person's near side: the points are closer than the mesh centre.
    EXPECT_LT(s.centre.head<2>().norm(), out.joints.row(0).head<2>().norm() + 0.05);
  }
  HMR_EXPECT_THROW_WITH(data.get("train", 999), InputError, "no sample 999 in split 'train'");
}

TEST(PersonDataset, BadInputsGiveClearErrors) {
  test::TempDir dir;
  HMR_EXPECT_THROW_WITH(PersonDataset::open(dir.path()), InputError, "index.json: cannot open");
  test::writeText(dir / "index.json", R"({"format": "something-else", "version": 1})");
  HMR_EXPECT_THROW_WITH(PersonDataset::open(dir.path()), InputError, "not an hmr-persons dataset");
  PersonDatasetOptions o;
  o.count = 0;
  EXPECT_EQ(o.Check(), "count must lie in [1, 100000000] (got 0)");
  o.count = 1;
  o.person.min_distance_m = 30;
  o.person.max_distance_m = 10;
  EXPECT_EQ(o.Check(), "person.max_distance_m must lie in [min_distance_m = 30, 200] (got 10)");
}

TEST(Scene, FramesCarryLabelsMatchingTheGroundTruth) {
  HMR_SKIP_WITHOUT_SHARED_MOTIONS();
  test::TempDir dir;
  SceneSynthOptions o;
  o.persons = 4;
  o.frames = 2;
  o.seed = 3;
  o.noise = false;
  const SceneSummary s = writeScene(dir.path(), openBody(), &motions(), builtinSensor("hdl64e"), o);
  EXPECT_EQ(s.frames, 2);
  for (int f = 0; f < 2; ++f) {
    const PointCloud cloud = readPcd(dir / fmt::format("frame_{:06d}.pcd", f));
    const nlohmann::json gt = readJsonFile(dir / fmt::format("frame_{:06d}.gt.json", f));
    EXPECT_GT(cloud.size(), 50000u);
    ASSERT_EQ(cloud.label.size(), cloud.size());
    ASSERT_EQ(gt["persons"].size(), 4u);
    for (const auto& person : gt["persons"]) {
      const auto id = person["id"].get<std::uint32_t>();
      int count = 0;
      const Eigen::Vector3f centre(person["box"]["center"][0].get<float>(),
                                   person["box"]["center"][1].get<float>(),
                                   person["box"]["center"][2].get<float>());
      const float radius = 0.5f * Eigen::Vector3f(person["box"]["size"][0].get<float>(),
                                                  person["box"]["size"][1].get<float>(),
                                                  person["box"]["size"][2].get<float>())
                                      .norm();
      for (std::size_t i = 0; i < cloud.size(); ++i) {
        if (cloud.label[i] != id) continue;
        ++count;
        EXPECT_LT((cloud.points[i] - centre).norm(), radius + 0.01f);
      }
      EXPECT_EQ(count, person["num_points"].get<int>());
      EXPECT_EQ(person["joints"].size(), 24u);
      // The parameters reproduce the joints: all 24, every coordinate.
      const BodyParams p = bodyParamsFromJson(person, "gt");
      const BodyOutput out = openBody().forward(p);
      double worst = 0;
      for (int k = 0; k < kNumJoints; ++k) {
        ASSERT_EQ(person["joints"][static_cast<std::size_t>(k)].size(), 3u);
        for (int c = 0; c < 3; ++c)
          worst = std::max(
              worst,
              std::abs(out.joints(k, c) -
                       person["joints"][static_cast<std::size_t>(k)][static_cast<std::size_t>(c)]
                           .get<double>()));
      }
      EXPECT_LT(worst, 1e-6) << "person " << id << ": joints differ from the parameters' by "
                             << worst << " m";
    }
  }
}

// Crossings meet mid-sequence, groups walk side by side at one pace, idle people move.
TEST(Scene, CrossingsGroupsAndIdlePeople) {
  HMR_SKIP_WITHOUT_SHARED_MOTIONS();
  test::TempDir dir;
  SceneSynthOptions o;
  o.persons = 10;
  o.crossings = 1;
  o.groups = 1;
  o.idle_motion = true;
  o.frames = 11;
  o.seed = 21;
  o.clutter = SceneClutter::kNone;
  writeScene(dir.path(), openBody(), &motions(), builtinSensor("vlp16"), o);
  std::vector<std::vector<Eigen::Vector2d>> at(11);  // per frame, per person: box centre
  std::vector<std::vector<std::string>> activity(11);
  for (int f = 0; f < 11; ++f) {
    const nlohmann::json gt = readJsonFile(dir / fmt::format("frame_{:06d}.gt.json", f));
    for (const auto& p : gt["persons"]) {
      at[f].emplace_back(p["box"]["center"][0].get<double>(), p["box"]["center"][1].get<double>());
      activity[f].push_back(p["activity"].get<std::string>());
    }
  }
  const auto dist = [&](int f, int a, int b) { return (at[f][a] - at[f][b]).norm(); };
  // Persons 1 and 2 (indices 0, 1) cross at frame 5 (box centres within a body's width).
  EXPECT_LT(dist(5, 0, 1), 0.35);
  EXPECT_GT(dist(0, 0, 1), 1.0);
  EXPECT_GT(dist(10, 0, 1), 1.0);
  // Persons 3 and 4 keep 0.7-0.9 m apart (their gait sways the boxes a little).
  for (int f = 0; f < 11; ++f) {
    EXPECT_GT(dist(f, 2, 3), 0.5) << f;
    EXPECT_LT(dist(f, 2, 3), 1.1) << f;
  }
  EXPECT_GT((at[10][2] - at[0][2]).norm(), 0.5);  // they walk
  // Standing people are not frozen.
  int standing = 0, moved = 0;
  for (std::size_t k = 4; k < at[0].size(); ++k) {
    if (activity[0][k] == "clip" || activity[0][k] == "sit") continue;
    ++standing;
    moved += (at[10][k] - at[0][k]).norm() > 0.005 ? 1 : 0;
  }
  EXPECT_GT(standing, 0);
  EXPECT_EQ(moved, standing);
  o.crossings = 4;
  o.groups = 2;
  EXPECT_NE(o.Check().find("crossings"), std::string::npos);
}

}  // namespace
}  // namespace hmr

// The readers: dataset layouts (KITTI object, Human-M3, Waymo, LiDARHuman26M, SLOPER4D).
#include "readers_support.h"

namespace hmr {
namespace {

TEST(DatasetLayouts, KittiObjectLayoutFromTheSplitOrTheRoot) {
  test::TempDir dir;
  for (const char* sub : {"training/velodyne", "training/label_2", "training/calib",
                          "testing/velodyne", "testing/calib"})
    std::filesystem::create_directories(dir / sub);
  for (const char* id : {"000010", "000002"})
    writeKittiScan(dir / "training/velodyne" / (std::string(id) + ".bin"), {{{5, 0, -1, 0.2f}}});
  writeKittiScan(dir / "testing/velodyne/000001.bin", {{{5, 0, -1, 0.2f}}});
  std::string layout;
  std::vector<FrameRef> frames = enumerateFrames(dir.path(), &layout);
  EXPECT_EQ(layout, "kitti");
  ASSERT_EQ(frames.size(), 2u) << "the root means training/";
  EXPECT_EQ(frames[0].id, "000002");
  EXPECT_EQ(frames[1].id, "000010");
  frames = enumerateFrames(dir / "testing", &layout);
  EXPECT_EQ(layout, "kitti");
  ASSERT_EQ(frames.size(), 1u);
  std::filesystem::remove(dir / "testing/velodyne/000001.bin");
  HMR_EXPECT_THROW_WITH(enumerateFrames(dir / "testing"), InputError, "velodyne: no .bin scans");
}

nlohmann::json smplJson(double tx) {
  return {{"global_orient", {0, 0, 0}},
          {"body_pose", std::vector<double>(63, 0.0)},
          {"transl", {tx, 0, 0}},
          {"betas", std::vector<double>(10, 0.0)}};
}

TEST(DatasetLayouts, HumanM3ScenesPairCloudsWithBodies) {
  test::TempDir dir;
  const auto scene = dir / "test/scene_a";
  std::filesystem::create_directories(scene / "pointcloud");
  std::filesystem::create_directories(scene / "smpl_estimated");
  PointCloud c;
  c.points = {{1, 2, 3}};
  writePcd(scene / "pointcloud/000003.pcd", c);
  writePcd(scene / "pointcloud/000004.pcd", c);
  writeJsonFile(scene / "smpl_estimated/3.json", {{"7", smplJson(2.0)}});
  std::string layout;
  const auto frames = enumerateFrames(dir.path(), &layout);
  EXPECT_EQ(layout, "human-m3");
  ASSERT_EQ(frames.size(), 2u);
  EXPECT_EQ(frames[0].id, "test/scene_a/000003");
  Frame f = registry().read(frames[0].cloud);
  ASSERT_TRUE(frames[0].annotate);
  frames[0].annotate(f);
  ASSERT_EQ(f.persons.size(), 1u);
  EXPECT_EQ(f.persons[0].id, 7);
  EXPECT_DOUBLE_EQ(f.persons[0].params->transl.x(), 2.0);
  EXPECT_FALSE(frames[1].annotate);  // no annotation file for frame 4
  // A person id that is not a non-negative integer is an error naming the file (it once
  // became person 0 silently).
  for (const char* bad : {"seven", "7a", "-1", "", "99999999999"}) {
    SCOPED_TRACE(std::string("id '") + bad + "'");
    writeJsonFile(scene / "smpl_estimated/3.json", {{"7", smplJson(1.0)}, {bad, smplJson(2.0)}});
    Frame g = registry().read(frames[0].cloud);
    HMR_EXPECT_THROW_WITH(
        frames[0].annotate(g), InputError,
        "3.json: person id '" + std::string(bad) + "' is not a non-negative integer");
  }
}

TEST(DatasetLayouts, WaymoKeypointsBecomeSmplKeypoints) {
  test::TempDir dir;
  std::filesystem::create_directories(dir / "pointcloud");
  std::filesystem::create_directories(dir / "keypoints_3d");
  PointCloud c;
  c.points = {{1, 2, 3}};
  writePcd(dir / "pointcloud/1650000000.pcd", c);
  writeJsonFile(dir / "keypoints_3d/1650000000.json",
                {{"persons",
                  {{{"id", 3},
                    {"box", {{"center", {5, 0, 0}}, {"size", {0.8, 0.6, 1.8}}, {"yaw", 0.1}}},
                    {"keypoints", {{"left_knee", {5, 0.1, -1.2}}, {"nose", {5, 0, 0}}}}}}}});
  const auto frames = enumerateFrames(dir.path());
  ASSERT_EQ(frames.size(), 1u);
  Frame f = registry().read(frames[0].cloud);
  frames[0].annotate(f);
  ASSERT_EQ(f.persons.size(), 1u);
  EXPECT_EQ(f.persons[0].keypoints.count(), 1);  // the nose has no SMPL joint
  EXPECT_DOUBLE_EQ(f.persons[0].keypoints.positions(4, 2), -1.2);
  EXPECT_NEAR(f.persons[0].box->yaw, 0.1, 1e-12);
  writeJsonFile(dir / "keypoints_3d/1650000000.json",
                {{"persons", {{{"keypoints", {{"left_toe", {5, 0.1, -1.2}}}}}}}});
  Frame g = registry().read(frames[0].cloud);
  HMR_EXPECT_THROW_WITH(frames[0].annotate(g), InputError, "person 1: unknown keypoint 'left_toe'");
  // Points and boxes go through the shared readers (keypointFromJson, boxFromJson).
  writeJsonFile(dir / "keypoints_3d/1650000000.json",
                {{"persons", {{{"keypoints", {{"left_knee", {5, "x", -1.2}}}}}}}});
  HMR_EXPECT_THROW_WITH(frames[0].annotate(g), InputError,
                        "person 1: keypoint 'left_knee' holds a non-finite or non-numeric");
  writeJsonFile(dir / "keypoints_3d/1650000000.json",
                {{"persons", {{{"box", {{"center", {5, 0, 0}}, {"size", {0.8, -1, 1.8}}}}}}}});
  HMR_EXPECT_THROW_WITH(frames[0].annotate(g), InputError, "person 1: box centre/size/yaw");
}

TEST(DatasetLayouts, LidarHuman26MAndSloper4dAreSegmentedPersons) {
  test::TempDir dir;
  std::filesystem::create_directories(dir / "labels/3d/segment/24");
  std::filesystem::create_directories(dir / "labels/3d/pose/24");
  test::writeText(dir / "labels/3d/segment/24/5.ply",
                  "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
                  "property float z\nend_header\n1 2 3\n");
  std::vector<double> pose(72, 0.0);
  writeJsonFile(dir / "labels/3d/pose/24/5.json",
                {{"beta", std::vector<double>(10, 0.1)}, {"pose", pose}, {"trans", {1, 2, 3}}});
  std::string layout;
  auto frames = enumerateFrames(dir.path(), &layout);
  EXPECT_EQ(layout, "lidarhuman26m");
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_EQ(frames[0].id, "24/5");
  Frame f = registry().read(frames[0].cloud);
  frames[0].annotate(f);
  EXPECT_TRUE(f.single_person);
  EXPECT_DOUBLE_EQ(f.persons.at(0).params->betas[3], 0.1);

  test::TempDir s;
  std::filesystem::create_directories(s / "points");
  test::writeText(s / "points/0.ply", test::readText(dir / "labels/3d/segment/24/5.ply"));
  nlohmann::json frame = {{"cloud", "points/0.ply"},
                          {"pose", pose},
                          {"trans", {0, 0, 1}},
                          {"betas", std::vector<double>(10, 0.0)}};
  writeJsonFile(s / "sloper4d.json",
                {{"format", "sloper4d-export"}, {"version", 1}, {"frames", {frame}}});
  frames = enumerateFrames(s.path(), &layout);
  EXPECT_EQ(layout, "sloper4d");
  ASSERT_EQ(frames.size(), 1u);
  Frame g = registry().read(frames[0].cloud);
  frames[0].annotate(g);
  EXPECT_TRUE(g.single_person);
  EXPECT_DOUBLE_EQ(g.persons.at(0).params->transl.z(), 1);
  writeJsonFile(s / "sloper4d.json",
                {{"format", "sloper4d-export"}, {"version", 1}, {"frames", {{{"pose", pose}}}}});
  HMR_EXPECT_THROW_WITH(enumerateFrames(s.path()), InputError,
                        "frames[0]: key 'cloud' (path) is missing");
}

}  // namespace
}  // namespace hmr

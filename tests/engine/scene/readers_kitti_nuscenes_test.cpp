// The readers: KITTI and nuScenes scans with their boxes, and the real sweeps.
#include "readers_support.h"

namespace hmr {
namespace {

TEST(KittiReader, ReadsScanAndTurnsCameraBoxesIntoLidarBoxes) {
  test::TempDir dir;
  for (const char* sub : {"velodyne", "label_2", "calib"})
    std::filesystem::create_directories(dir / sub);
  writeKittiScan(dir / "velodyne/000007.bin",
                 {{{10.27f, -1, -0.83f, 0.3f}}, {{std::nanf(""), 0, 0, 0}}, {{1, 2, 3, 0.9f}}});
  // KITTI's usual extrinsics: x_cam = -y_velo, y_cam = -z_velo - 0.08, z_cam = x_velo - 0.27.
  test::writeText(dir / "calib/000007.txt",
                  "P0: 1 0 0 0 0 1 0 0 0 0 1 0\nR0_rect: 1 0 0 0 1 0 0 0 1\n"
                  "Tr_velo_to_cam: 0 -1 0 0 0 0 -1 -0.08 1 0 0 -0.27\n");
  test::writeText(dir / "label_2/000007.txt",
                  "Car 0 0 0 0 0 0 0 1.5 1.6 3.9 5 1.6 20 0\n"
                  "Pedestrian 0 0 0 0 0 0 0 1.7 0.6 0.8 1 1.6 10 0\n");
  const Frame f = registry().read(dir / "velodyne/000007.bin");
  EXPECT_EQ(f.reader, "kitti");
  EXPECT_EQ(f.cloud.size(), 2u);
  EXPECT_EQ(f.dropped_non_finite, 1u);
  ASSERT_EQ(f.persons.size(), 1u);  // the car is not a person
  const Box3& box = *f.persons[0].box;
  // Bottom centre (1, 1.6, 10) in the camera, lifted by h/2 = 0.85.
  EXPECT_NEAR(box.center.x(), 10.27, 1e-9);
  EXPECT_NEAR(box.center.y(), -1.0, 1e-9);
  EXPECT_NEAR(box.center.z(), -0.83, 1e-9);
  EXPECT_NEAR(box.yaw, -M_PI / 2, 1e-9);  // ry = 0 runs along the camera's x = -y_velo
  EXPECT_NEAR(box.size.x(), 0.8, 1e-12);
  EXPECT_NEAR(box.size.z(), 1.7, 1e-12);
  EXPECT_TRUE(box.contains(f.cloud.points[0].cast<double>()));
}

TEST(KittiReader, BadInputIsReported) {
  test::TempDir dir;
  std::filesystem::create_directories(dir / "velodyne");
  std::filesystem::create_directories(dir / "label_2");
  test::writeText(dir / "velodyne/odd.bin", std::string(17, '\0'));
  // 17 bytes is not a KITTI scan: no reader takes it.
  HMR_EXPECT_THROW_WITH(registry().read(dir / "velodyne/odd.bin"), InputError,
                        "no reader recognises this file");
  writeKittiScan(dir / "velodyne/1.bin", {{{1, 2, 3, 0}}});
  test::writeText(dir / "label_2/1.txt", "Pedestrian 0 0\n");
  HMR_EXPECT_THROW_WITH(registry().read(dir / "velodyne/1.bin"), InputError,
                        "labels need the calibration");
  std::filesystem::create_directories(dir / "calib");
  test::writeText(dir / "calib/1.txt", "R0_rect: 1 0 0 0 1 0 0 0 1\nTr_velo_to_cam: 1 2 3\n");
  HMR_EXPECT_THROW_WITH(registry().read(dir / "velodyne/1.bin"), InputError,
                        "1.txt: line 2: Tr_velo_to_cam needs 12 numbers, found 3");
  test::writeText(dir / "calib/1.txt",
                  "R0_rect: 1 0 0 0 1 0 0 0 1\nTr_velo_to_cam: 0 -1 0 0 0 0 -1 0 1 0 0 0\n");
  HMR_EXPECT_THROW_WITH(registry().read(dir / "velodyne/1.bin"), InputError,
                        "label_2/1.txt: line 1: a KITTI label needs a type and 14 numbers");
}

// The real frames of ../shared/realdata (written by other tools: KITTI's recorder, nuScenes'
// devkit export): each is read by its own reader, told apart by content (both are .bin).
TEST(RealData, KittiAndNuScenesSweepsReadWithTheirBoxes) {
  HMR_SKIP_WITHOUT_REAL_DATA();
  const std::filesystem::path real = test::realDataDir();
  const Frame kitti = registry().read(real / "kitti_000008.bin");
  EXPECT_EQ(kitti.reader, "kitti");
  EXPECT_EQ(kitti.cloud.size() + kitti.dropped_non_finite, 17238u);
  const Frame nus = registry().read(real / "nuscenes_lidar_top_1532402927647951.bin");
  EXPECT_EQ(nus.reader, "nuscenes");
  EXPECT_EQ(nus.cloud.size() + nus.dropped_non_finite, 34688u);
  ASSERT_EQ(nus.persons.size(), 30u) << "the 30 pedestrians of the boxes export";
  const PersonAnnotation& first = nus.persons.front();
  ASSERT_TRUE(first.box.has_value());
  EXPECT_NEAR(first.box->center.x(), 18.414, 1e-9);
  EXPECT_NEAR(first.box->size.z(), 1.642, 1e-9);
  EXPECT_NEAR(first.box->yaw, 3.1241, 1e-9);
  EXPECT_EQ(first.num_points, 1);
}

TEST(NuScenesReader, BadInputIsReported) {
  test::TempDir dir;
  std::string sweep;
  for (int i = 0; i < 4; ++i) {
    const float q[5] = {1.0f + i, 2, -1, 10, 7};
    sweep.append(reinterpret_cast<const char*>(q), 20);
  }
  test::writeText(dir / "s.pcd.bin", sweep);
  EXPECT_EQ(registry().read(dir / "s.pcd.bin").reader, "nuscenes");
  EXPECT_TRUE(registry().read(dir / "s.pcd.bin").persons.empty()) << "no boxes file: no persons";
  test::writeText(dir / "s.boxes.json", R"({"objects": [{"category": "human.pedestrian.adult",
    "center": [1, 2, 0], "size_lwh": [0.5, 0, 1.7], "yaw": 0}]})");
  HMR_EXPECT_THROW_WITH(registry().read(dir / "s.pcd.bin"), InputError,
                        "s.boxes.json: objects[0]: key 'size_lwh' must be positive");
  test::writeText(dir / "s.boxes.json",
                  R"({"objects": [{"category": "pedestrian", "center": [1, 2]}]})");
  HMR_EXPECT_THROW_WITH(registry().read(dir / "s.pcd.bin"), InputError,
                        "s.boxes.json: objects[0]: key 'center' needs 3 numbers");
  test::writeText(dir / "s.boxes.json", R"({"objects": [{"category": "car", "center": [1, 2]}]})");
  EXPECT_TRUE(registry().read(dir / "s.pcd.bin").persons.empty()) << "only pedestrians are persons";
  test::writeText(dir / "s.boxes.json", R"({"objects": 3})");
  HMR_EXPECT_THROW_WITH(registry().read(dir / "s.pcd.bin"), InputError,
                        "key 'objects' is not an array");
  // Ring indices that are not whole numbers: not a nuScenes sweep (and not KITTI either).
  std::string odd = sweep;
  const float bad = 7.5f;
  std::memcpy(odd.data() + 16, &bad, 4);
  test::writeText(dir / "odd.bin", odd);
  HMR_EXPECT_THROW_WITH(registry().read(dir / "odd.bin"), InputError,
                        "no reader recognises this file");
}

}  // namespace
}  // namespace hmr

namespace hmr {
namespace {

// The Argoverse 2 sweep as shared: KITTI's layout (four float32 a point) with our boxes export
// beside it; AV2 labels the whole sweep.
TEST(RealData, Av2SweepReadsAsKittiWithItsBoxes) {
  HMR_SKIP_WITHOUT_REAL_DATA();
  const Frame av2 = registry().read(test::realDataDir() / "av2_315973157959879000.bin");
  EXPECT_EQ(av2.reader, "kitti");
  EXPECT_EQ(av2.cloud.size() + av2.dropped_non_finite, 100660u);
  ASSERT_EQ(av2.persons.size(), 16u) << "the 16 pedestrians of the boxes export";
  int with_points = 0;
  for (const PersonAnnotation& a : av2.persons) with_points += a.num_points >= 30 ? 1 : 0;
  EXPECT_EQ(with_points, 4) << "README: 4 pedestrians have 30-102 points";
}

TEST(KittiReader, BoxesBesideAScanWithoutKittiLabelsAreRead) {
  test::TempDir dir;
  writeKittiScan(dir / "7.bin", {{{1, 2, 0, 5}}, {{3, 4, 1, 9}}});
  EXPECT_TRUE(registry().read(dir / "7.bin").persons.empty());
  test::writeText(dir / "7.boxes.json", R"({"objects": [{"category": "pedestrian",
    "center": [1, 2, 0.9], "size_lwh": [0.6, 0.6, 1.8], "yaw": 0.5, "num_lidar_pts": 40}]})");
  const Frame f = registry().read(dir / "7.bin");
  ASSERT_EQ(f.persons.size(), 1u);
  EXPECT_NEAR(f.persons[0].box->yaw, 0.5, 1e-12);
  EXPECT_EQ(f.persons[0].num_points, 40);
  test::writeText(dir / "7.boxes.json", R"({"objects": [{"category": "pedestrian"}]})");
  HMR_EXPECT_THROW_WITH(registry().read(dir / "7.bin"), InputError, "7.boxes.json: objects[0]");
}

}  // namespace
}  // namespace hmr

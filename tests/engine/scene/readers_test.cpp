// The frame readers (plugins/) on real files written here, good and bad.
#include <gtest/gtest.h>
#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>

#include <array>
#include <cmath>
#include <cstring>
#include <iostream>
#include <limits>
#include <nlohmann/json.hpp>

#include "builtin_readers_env.h"
#include "hmr/core/error.h"
#include "hmr/io/json_file.h"
#include "hmr/io/point_cloud.h"
#include "hmr/frame/reader.h"
#include "fixtures.h"
#include "las_writer.h"
#include "shared_dirs.h"
#include "test_util.h"

namespace hmr {
namespace {

const ReaderRegistry& registry() {
  return ReaderRegistry::global();
}

// ---- PCD ----

TEST(PcdReader, ReadsAsciiBinaryAndCompressed) {
  test::TempDir dir;
  test::writeText(
      dir / "a.pcd",
      "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z intensity\nSIZE 4 4 4 4\nTYPE F F F F\n"
      "COUNT 1 1 1 1\nWIDTH 3\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 3\nDATA ascii\n"
      "1 2 3 0.5\nnan 0 0 1\n4 5 6 0.25\n");
  const Frame a = registry().read(dir / "a.pcd");
  EXPECT_EQ(a.reader, "pcd");
  ASSERT_EQ(a.cloud.size(), 2u);
  EXPECT_EQ(a.points_in_file, 3u);
  EXPECT_EQ(a.dropped_non_finite, 1u);
  EXPECT_FLOAT_EQ(a.cloud.points[1].z(), 6);
  EXPECT_FLOAT_EQ(a.cloud.intensity[1], 0.25f);

  PointCloud c;
  c.points = {{1, 2, 3}, {-4, 5, -6}};
  c.intensity = {0.1f, 0.2f};
  c.label = {0, 7};
  writePcd(dir / "b.pcd", c);
  const Frame b = registry().read(dir / "b.pcd");
  ASSERT_EQ(b.cloud.size(), 2u);
  EXPECT_FLOAT_EQ(b.cloud.points[1].x(), -4);
  ASSERT_EQ(b.cloud.label.size(), 2u);
  EXPECT_EQ(b.cloud.label[1], 7u);

  pcl::PointCloud<pcl::PointXYZI> pc;
  for (int i = 0; i < 100; ++i) pc.push_back(pcl::PointXYZI(0.1f * i, 1, 2, 0.5f));
  pcl::io::savePCDFileBinaryCompressed((dir / "c.pcd").string(), pc);
  const Frame cc = registry().read(dir / "c.pcd");
  ASSERT_EQ(cc.cloud.size(), 100u);
  EXPECT_NEAR(cc.cloud.points[99].x(), 9.9, 1e-5);
}

TEST(PcdReader, OriginSurvivesWriteAndRead) {
  test::TempDir dir;
  PointCloud c;
  c.origin = {637177.98, 849393.95, 411.19};  // not whole metres: written with every digit
  c.points = {{0, 0, 0}, {1.5f, -2.25f, 0.125f}};
  writePcd(dir / "geo.pcd", c);
  const PointCloud r = readPcd(dir / "geo.pcd");
  EXPECT_EQ(r.origin, c.origin);
  EXPECT_EQ(r.points, c.points);
  const Frame f = registry().read(dir / "geo.pcd");
  EXPECT_EQ(f.cloud.origin, c.origin);
  EXPECT_EQ(f.cloud.points, c.points);
  // A PCD of other tools with large double coordinates and no viewpoint: an automatic origin.
  test::writeText(dir / "big.pcd",
                  "VERSION 0.7\nFIELDS x y z\nSIZE 8 8 8\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 2\n"
                  "HEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 2\nDATA ascii\n"
                  "637177.981 849393.952 411.193\n636001.764 848935.207 406.262\n");
  const Frame b = registry().read(dir / "big.pcd");
  ASSERT_EQ(b.cloud.size(), 2u);
  EXPECT_EQ(b.cloud.origin, Eigen::Vector3d(637178, 849394, 411));
  const Eigen::Vector3d second = b.cloud.origin + b.cloud.points[1].cast<double>();
  EXPECT_NEAR(second.x(), 636001.764, 1e-3);
  EXPECT_NEAR(second.y(), 848935.207, 1e-3);
  EXPECT_NEAR(second.z(), 406.262, 1e-3);
  test::writeText(dir / "vp.pcd",
                  "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 1\n"
                  "HEIGHT 1\nVIEWPOINT 0 0 nan 1 0 0 0\nPOINTS 1\nDATA ascii\n1 2 3\n");
  HMR_EXPECT_THROW_WITH(registry().read(dir / "vp.pcd"), InputError,
                        "vp.pcd: PCD VIEWPOINT at offset 76 is not 7 finite numbers");
}

std::string pcdHeader(const std::string& points, const std::string& width,
                      const std::string& data) {
  return "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH " + width +
         "\nHEIGHT 1\nPOINTS " + points + "\nDATA " + data + "\n";
}

TEST(PcdReader, LyingHeadersAndTruncationNameFileAndOffset) {
  test::TempDir dir;
  test::writeText(dir / "mismatch.pcd", pcdHeader("5", "3", "ascii") + "1 2 3\n");
  HMR_EXPECT_THROW_WITH(registry().read(dir / "mismatch.pcd"), InputError,
                        "mismatch.pcd: PCD header says POINTS 5 but WIDTH x HEIGHT is 3 x 1");
  // Binary data shorter than the header promises: refused before PCL reads past the end.
  std::string bin = pcdHeader("1000", "1000", "binary");
  const std::size_t offset = bin.size();
  bin += std::string(24, '\0');
  test::writeText(dir / "short.pcd", bin);
  HMR_EXPECT_THROW_WITH(registry().read(dir / "short.pcd"), InputError,
                        "short.pcd: PCD header says 1000 points (12000 bytes from offset " +
                            std::to_string(offset) + ")");
  test::writeText(dir / "lines.pcd", pcdHeader("3", "3", "ascii") + "1 2 3\n4 5 6\n");
  HMR_EXPECT_THROW_WITH(registry().read(dir / "lines.pcd"), InputError,
                        "says 3 points but the ascii data from offset");
  test::writeText(dir / "count.pcd", pcdHeader("-4", "3", "ascii"));
  HMR_EXPECT_THROW_WITH(registry().read(dir / "count.pcd"), InputError,
                        "PCD header field POINTS at offset");
  test::writeText(dir / "nodata.pcd", "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\n");
  HMR_EXPECT_THROW_WITH(registry().read(dir / "nodata.pcd"), InputError, "has no DATA line");
  std::string comp = pcdHeader("10", "10", "binary_compressed");
  test::putLe<std::uint32_t>(comp, 1000, comp.size());
  test::putLe<std::uint32_t>(comp, 120, comp.size());
  test::writeText(dir / "comp.pcd", comp);
  HMR_EXPECT_THROW_WITH(registry().read(dir / "comp.pcd"), InputError, "truncated at offset");
  // Zero points is an empty frame, not an error.
  test::writeText(dir / "empty.pcd", pcdHeader("0", "0", "ascii"));
  EXPECT_EQ(registry().read(dir / "empty.pcd").cloud.size(), 0u);
}

// ---- PLY ----

TEST(PlyReader, ReadsAsciiAndBothEndiannesses) {
  test::TempDir dir;
  test::writeText(dir / "a.ply",
                  "ply\nformat ascii 1.0\ncomment x\nelement vertex 3\nproperty float x\n"
                  "property float y\nproperty float z\nproperty uchar intensity\n"
                  "element face 1\nproperty list uchar int vertex_indices\nend_header\n"
                  "1 2 3 10\n4 5 6 20\ninf 0 0 0\n3 0 1 2\n");
  const Frame a = registry().read(dir / "a.ply");
  EXPECT_EQ(a.reader, "ply");
  ASSERT_EQ(a.cloud.size(), 2u);
  EXPECT_EQ(a.dropped_non_finite, 1u);
  EXPECT_FLOAT_EQ(a.cloud.intensity[1], 20);
  for (const bool big : {false, true}) {
    std::string s = std::string("ply\nformat ") +
                    (big ? "binary_big_endian" : "binary_little_endian") +
                    " 1.0\nelement vertex 2\nproperty double x\nproperty double y\n"
                    "property double z\nproperty ushort intensity\nend_header\n";
    auto add = [&](auto v) {
      using T = decltype(v);
      char b[sizeof(T)];
      std::memcpy(b, &v, sizeof(T));
      if (big) std::reverse(b, b + sizeof(T));
      s.append(b, sizeof(T));
    };
    add(1.5);
    add(-2.5);
    add(3.0);
    add(std::uint16_t{300});
    add(7.0);
    add(8.0);
    add(9.0);
    add(std::uint16_t{5});
    test::writeText(dir / "b.ply", s);
    const Frame b = registry().read(dir / "b.ply");
    ASSERT_EQ(b.cloud.size(), 2u) << big;
    EXPECT_FLOAT_EQ(b.cloud.points[0].y(), -2.5f) << big;
    EXPECT_FLOAT_EQ(b.cloud.intensity[0], 300) << big;
    EXPECT_FLOAT_EQ(b.cloud.points[1].z(), 9) << big;
  }
}

TEST(PlyReader, BadInputIsReported) {
  test::TempDir dir;
  const std::string head =
      "ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\nproperty float x\n"
      "property float y\nproperty float z\nend_header\n";
  test::writeText(dir / "lie.ply", head + std::string(24, '\0'));
  HMR_EXPECT_THROW_WITH(registry().read(dir / "lie.ply"), InputError,
                        "lie.ply: PLY header says 4000000000 'vertex' items");
  test::writeText(dir / "ascii.ply",
                  "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
                  "property float z\nend_header\n1 2 3\n4 five 6\n");
  HMR_EXPECT_THROW_WITH(registry().read(dir / "ascii.ply"), InputError,
                        "ascii.ply: ascii data line 2 (vertex item 1): not a number 'five'");
  test::writeText(dir / "noxyz.ply",
                  "ply\nformat ascii 1.0\nelement vertex 1\nproperty float u\nend_header\n1\n");
  HMR_EXPECT_THROW_WITH(registry().read(dir / "noxyz.ply"), InputError,
                        "no vertex element with x, y, z");
  test::writeText(dir / "type.ply",
                  "ply\nformat ascii 1.0\nelement vertex 1\nproperty float128 x\nend_header\n1\n");
  HMR_EXPECT_THROW_WITH(registry().read(dir / "type.ply"), InputError,
                        "header line 4: bad property");
  test::writeText(dir / "cut.ply", "ply\nformat ascii 1.0\nelement vertex 1\n");
  HMR_EXPECT_THROW_WITH(registry().read(dir / "cut.ply"), InputError, "has no 'end_header'");
}

// ---- KITTI ----

void writeKittiScan(const std::filesystem::path& file,
                    const std::vector<std::array<float, 4>>& pts) {
  std::string bytes;
  for (const auto& p : pts) bytes.append(reinterpret_cast<const char*>(p.data()), 16);
  test::writeText(file, bytes);
}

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
  test::writeText(dir / "s.boxes.json", R"({"objects": [{"category": "pedestrian", "center": [1, 2]}]})");
  HMR_EXPECT_THROW_WITH(registry().read(dir / "s.pcd.bin"), InputError,
                        "s.boxes.json: objects[0]: key 'center' needs 3 numbers");
  test::writeText(dir / "s.boxes.json", R"({"objects": [{"category": "car", "center": [1, 2]}]})");
  EXPECT_TRUE(registry().read(dir / "s.pcd.bin").persons.empty()) << "only pedestrians are persons";
  test::writeText(dir / "s.boxes.json", R"({"objects": 3})");
  HMR_EXPECT_THROW_WITH(registry().read(dir / "s.pcd.bin"), InputError, "key 'objects' is not an array");
  // Ring indices that are not whole numbers: not a nuScenes sweep (and not KITTI either).
  std::string odd = sweep;
  const float bad = 7.5f;
  std::memcpy(odd.data() + 16, &bad, 4);
  test::writeText(dir / "odd.bin", odd);
  HMR_EXPECT_THROW_WITH(registry().read(dir / "odd.bin"), InputError, "no reader recognises this file");
}

TEST(DatasetLayouts, KittiObjectLayoutFromTheSplitOrTheRoot) {
  test::TempDir dir;
  for (const char* sub : {"training/velodyne", "training/label_2", "training/calib", "testing/velodyne", "testing/calib"})
    std::filesystem::create_directories(dir / sub);
  for (const char* id : {"000010", "000002"}) writeKittiScan(dir / "training/velodyne" / (std::string(id) + ".bin"), {{{5, 0, -1, 0.2f}}});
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

// ---- LAS ----

TEST(LasReader, ReadsVersions12And14AllFormats) {
  test::TempDir dir;
  const int lengths[] = {20, 28, 26, 34, 57, 63, 30, 36, 38, 59, 67};
  for (int format = 0; format <= 10; ++format) {
    const int minor = format <= 5 ? 2 : 4;
    test::writeText(dir / "a.las", test::lasFile(minor, format, lengths[format] + 3,
                                                 {{{101.5, 99.25, -1.0}}, {{100, 100, 0.5}}}));
    const Frame f = registry().read(dir / "a.las");
    EXPECT_EQ(f.reader, "las");
    ASSERT_EQ(f.cloud.size(), 2u) << format;
    EXPECT_NEAR(f.cloud.points[0].x(), 101.5, 1e-4) << format;
    EXPECT_NEAR(f.cloud.points[0].y(), 99.25, 1e-4) << format;
    EXPECT_NEAR(f.cloud.points[0].z(), -1.0, 1e-4) << format;
    EXPECT_FLOAT_EQ(f.cloud.intensity[1], 1.0f);
  }
}

TEST(LasReader, BadInputIsReported) {
  test::TempDir dir;
  test::writeText(dir / "short.las", test::lasFile(2, 1, 20, {{{0, 0, 0}}}));
  HMR_EXPECT_THROW_WITH(registry().read(dir / "short.las"), InputError,
                        "point record length 20 at offset 105 is shorter than format 1 needs (28)");
  test::writeText(dir / "lie.las", test::lasFile(2, 0, 20, {{{0, 0, 0}}}, 1000000));
  HMR_EXPECT_THROW_WITH(registry().read(dir / "lie.las"), InputError,
                        "header says 1000000 points of 20 bytes from offset 227");
  std::string laz = test::lasFile(2, 0, 20, {{{0, 0, 0}}});
  test::putLe<std::uint8_t>(laz, 0x80, 104);
  test::writeText(dir / "laz.las", laz);
  HMR_EXPECT_THROW_WITH(registry().read(dir / "laz.las"), InputError, "compressed LAZ");
  std::string v15 = test::lasFile(2, 0, 20, {{{0, 0, 0}}});
  test::putLe<std::uint8_t>(v15, 5, 25);
  test::writeText(dir / "v15.las", v15);
  HMR_EXPECT_THROW_WITH(registry().read(dir / "v15.las"), InputError,
                        "v15.las: LAS version 1.5 at offset 24 is not supported (1.0-1.4)");
  test::writeText(dir / "cut.las", test::lasFile(2, 0, 20, {}).substr(0, 100));
  HMR_EXPECT_THROW_WITH(registry().read(dir / "cut.las"), InputError,
                        "cut.las: truncated at offset 104: the point data format needs 1 bytes");
}

TEST(LasReader, ReadsVersions10And11) {
  test::TempDir dir;
  for (const int minor : {0, 1}) {
    for (const int format : {0, 1}) {
      std::string las = test::lasFile(2, format, format == 0 ? 20 : 28,
                                      {{{101.5, 99.25, -1.0}}, {{100, 100, 0.5}}});
      test::putLe<std::uint8_t>(las, static_cast<std::uint8_t>(minor), 25);
      test::writeText(dir / "a.las", las);
      const Frame f = registry().read(dir / "a.las");
      ASSERT_EQ(f.cloud.size(), 2u) << minor << format;
      EXPECT_NEAR(f.cloud.points[0].x(), 101.5, 1e-4);
      EXPECT_NEAR(f.cloud.points[1].z(), 0.5, 1e-4);
    }
  }
}

// File coordinates of point i (double), as the reader promises them: origin + point.
Eigen::Vector3d fileXyz(const PointCloud& c, std::size_t i) {
  return c.origin + c.points[i].cast<double>();
}

TEST(LasReader, GeoreferencedCoordinatesKeepMillimetres) {
  test::TempDir dir;
  const std::vector<std::array<double, 3>> pts = {{{637177.981, 849393.952, 411.193}},
                                                  {{636001.764, 848935.207, 406.262}}};
  // Header bounds left zero: CloudBuilder picks the origin from the first point.
  test::writeText(dir / "a.las", test::lasFile(2, 1, 28, pts));
  // Header bounds given: their centre, rounded to metres.
  std::string bounded = test::lasFile(2, 1, 28, pts);
  const double bounds[6] = {637177.981, 636001.764, 849393.952, 848935.207, 411.193, 406.262};
  for (int k = 0; k < 6; ++k) test::putLe<double>(bounded, bounds[k], 179 + 8 * std::size_t(k));
  test::writeText(dir / "b.las", bounded);
  for (const char* name : {"a.las", "b.las"}) {
    SCOPED_TRACE(name);
    const Frame f = registry().read(dir / name);
    ASSERT_EQ(f.cloud.size(), 2u);
    EXPECT_EQ(f.cloud.origin, f.cloud.origin.array().round().matrix());  // whole metres
    EXPECT_GT(f.cloud.origin.x(), 6e5);
    for (std::size_t i = 0; i < 2; ++i)
      for (int k = 0; k < 3; ++k) EXPECT_NEAR(fileXyz(f.cloud, i)[k], pts[i][std::size_t(k)], 1e-3);
  }
  EXPECT_EQ(registry().read(dir / "a.las").cloud.origin, Eigen::Vector3d(637178, 849394, 411));
  EXPECT_EQ(registry().read(dir / "b.las").cloud.origin, Eigen::Vector3d(636590, 849165, 409));
}

// ---- Files written by PDAL's test suite (../shared/fixtures/las-from-pdal, see expected.json):
// point count, first point and bounds, in the file's coordinates, to 1 mm. ----

TEST(LasFromPdal, EveryFixtureReadsAsExpectedJsonSays) {
  HMR_LOAD_FIXTURES_OR_SKIP(expected, "las-from-pdal");
  const std::filesystem::path dir = test::fixtureDir("las-from-pdal");
  int read = 0, refused = 0;
  for (const auto& [name, want] : expected.items()) {
    SCOPED_TRACE(name);
    if (want.contains("error")) {  // the files a reader must refuse, clearly
      HMR_EXPECT_THROW_WITH(registry().read(dir / name), InputError,
                            name + ": " + want.at("error").get<std::string>());
      ++refused;
      continue;
    }
    const Frame f = registry().read(dir / name);
    ++read;
    EXPECT_EQ(f.reader, "las");
    const auto count = want.at("points").get<std::size_t>();
    EXPECT_EQ(f.points_in_file, count);
    ASSERT_EQ(f.cloud.size(), count);
    if (count == 0) continue;
    Eigen::Vector3d lo = fileXyz(f.cloud, 0), hi = lo;
    for (std::size_t i = 1; i < f.cloud.size(); ++i) {
      lo = lo.cwiseMin(fileXyz(f.cloud, i));
      hi = hi.cwiseMax(fileXyz(f.cloud, i));
    }
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(fileXyz(f.cloud, 0)[k], want.at("first_xyz").at(k).get<double>(), 1e-3) << k;
      EXPECT_NEAR(lo[k], want.at("min_xyz").at(k).get<double>(), 1e-3) << k;
      EXPECT_NEAR(hi[k], want.at("max_xyz").at(k).get<double>(), 1e-3) << k;
    }
  }
  EXPECT_EQ(read + refused, static_cast<int>(expected.size()));
  std::cout << "LAS files from PDAL: " << read << " read, " << refused << " refused\n";
}

TEST(LasFromPdal, AutzenKeepsMillimetresNear637km) {
  HMR_LOAD_FIXTURES_OR_SKIP(expected, "las-from-pdal");
  const nlohmann::json& want = expected.at("autzen_trim_7.las");
  const Frame f = registry().read(test::fixtureDir("las-from-pdal") / "autzen_trim_7.las");
  ASSERT_EQ(f.cloud.size(), want.at("points").get<std::size_t>());
  EXPECT_GT(f.cloud.origin.norm(), 1e5);  // a float alone would quantise to 6 cm here
  for (int k = 0; k < 3; ++k)
    EXPECT_NEAR(fileXyz(f.cloud, 0)[k], want.at("first_xyz").at(k).get<double>(), 1e-3);
  // Points relative to the origin stay small, so float holds them to well under 1 mm.
  for (const auto& p : f.cloud.points) ASSERT_LT(p.cwiseAbs().maxCoeff(), 1000.0f);
}

// ---- Registry, limits, sequences ----

TEST(ReaderRegistry, ContentDecidesAndUnknownFilesListFormats) {
  test::TempDir dir;
  // A PLY under a .pcd name is still read as PLY.
  test::writeText(dir / "x.pcd",
                  "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
                  "property float z\nend_header\n1 2 3\n");
  EXPECT_EQ(registry().read(dir / "x.pcd").reader, "ply");
  test::writeText(dir / "notes.txt", "hello");
  HMR_EXPECT_THROW_WITH(registry().read(dir / "notes.txt"), InputError,
                        "no reader recognises this file; known formats: ");
  HMR_EXPECT_THROW_WITH(registry().read(dir / "notes.txt"), InputError, "las (.las)");
  test::writeText(dir / "empty.pcd", "");
  HMR_EXPECT_THROW_WITH(registry().read(dir / "empty.pcd"), InputError,
                        "empty.pcd: the file is empty");
  HMR_EXPECT_THROW_WITH(registry().read(dir / "missing.pcd"), InputError,
                        "missing.pcd: no such file");
}

TEST(ReaderRegistry, CloudsOverThePointLimitAreRefusedUpFront) {
  test::TempDir dir;
  ReadOptions small;
  small.max_points = 2;
  writeKittiScan(dir / "k.bin", {{{1, 2, 3, 0}}, {{1, 2, 3, 0}}, {{1, 2, 3, 0}}});
  HMR_EXPECT_THROW_WITH(registry().read(dir / "k.bin", small), InputError,
                        "k.bin: 3 points exceed the limit of 2 points");
  test::writeText(dir / "p.pcd", pcdHeader("3", "3", "ascii") + "1 2 3\n4 5 6\n7 8 9\n");
  HMR_EXPECT_THROW_WITH(registry().read(dir / "p.pcd", small), InputError, "exceed the limit");
  test::writeText(dir / "l.las", test::lasFile(2, 0, 20, {{{0, 0, 0}}, {{0, 0, 0}}, {{0, 0, 0}}}));
  HMR_EXPECT_THROW_WITH(registry().read(dir / "l.las", small), InputError, "exceed the limit");
  // A 50 M-point header on a small file is refused without allocating anything.
  test::writeText(dir / "huge.pcd", pcdHeader("50000000", "50000000", "binary") + "xxxx");
  HMR_EXPECT_THROW_WITH(registry().read(dir / "huge.pcd"), InputError,
                        "50000000 points exceed the limit of 20000000");
}

TEST(Sequences, FoldersAreFramesInNaturalOrder) {
  test::TempDir dir;
  for (const char* name : {"frame10.pcd", "frame2.pcd", "frame1.bin", "readme.txt"})
    test::writeText(dir / name, "x");
  std::string layout;
  const auto frames = enumerateFrames(dir.path(), &layout);
  EXPECT_EQ(layout, "sequence");
  ASSERT_EQ(frames.size(), 3u);
  EXPECT_EQ(frames[0].id, "frame1");
  EXPECT_EQ(frames[1].id, "frame2");
  EXPECT_EQ(frames[2].id, "frame10");
  EXPECT_TRUE(naturalLess("a9", "a10"));
  EXPECT_FALSE(naturalLess("a010", "a9"));
  test::TempDir empty;
  HMR_EXPECT_THROW_WITH(enumerateFrames(empty.path()), InputError, "no readable frames");
}

// ---- Dataset layouts ----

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
    HMR_EXPECT_THROW_WITH(frames[0].annotate(g), InputError,
                          "3.json: person id '" + std::string(bad) +
                              "' is not a non-negative integer");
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

TEST(Box3, JsonRoundTripsAndRefusesBadValues) {
  Box3 b;
  b.center = {1.5, -2, 0.25};
  b.size = {0.8, 0.6, 0};  // a flat box is still a box
  b.yaw = -0.3;
  const Box3 c = boxFromJson(boxToJson(b), "t");
  EXPECT_EQ(c.center, b.center);
  EXPECT_EQ(c.size, b.size);
  EXPECT_EQ(c.yaw, b.yaw);
  auto box = [](const char* text) { return boxFromJson(nlohmann::json::parse(text), "f"); };
  EXPECT_EQ(box(R"({"center": [0, 0, 0], "size": [1, 1, 1]})").yaw, 0.0);
  HMR_EXPECT_THROW_WITH(box(R"({"center": [0, 0], "size": [1, 1, 1]})"), InputError,
                        "f: box 'center' and 'size' must each hold 3 numbers");
  HMR_EXPECT_THROW_WITH(box(R"({"center": [0, 0, 0], "size": [1, 1, 1], "yaw": "a"})"), InputError,
                        "f: box (center [3], size [3], yaw): unexpected JSON");
  HMR_EXPECT_THROW_WITH(box(R"({"size": [1, 1, 1]})"), InputError, "unexpected JSON structure");
  HMR_EXPECT_THROW_WITH(box(R"({"center": [0, 0, 0], "size": [1, -1, 1]})"), InputError,
                        "f: box centre/size/yaw must be finite, sizes >= 0");
}

TEST(ReaderRegistry, BuiltinReadersAreRegisteredOnceInPluginOrder) {
  ReaderRegistry& r = builtinReaders();
  EXPECT_EQ(&builtinReaders(), &r);  // later calls add nothing
  EXPECT_EQ(&r, &ReaderRegistry::global());
  std::vector<std::string> readers, layouts;
  for (const auto& x : r.readers()) readers.push_back(x->name());
  for (const auto& x : r.layouts()) layouts.push_back(x->name());
  EXPECT_EQ(readers, (std::vector<std::string>{"pcd", "ply", "kitti", "las", "nuscenes"}));
  EXPECT_EQ(layouts, (std::vector<std::string>{"kitti", "hmr-scene", "human-m3", "lidarhuman26m",
                                               "waymo", "sloper4d"}));
  ReaderRegistry fresh;  // an empty registry of one's own gets the same
  EXPECT_TRUE(fresh.readers().empty());
  registerBuiltinReaders(fresh);
  EXPECT_EQ(fresh.readers().size(), readers.size());
  EXPECT_EQ(fresh.layouts().size(), layouts.size());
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

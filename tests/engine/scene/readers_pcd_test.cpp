// The readers: PCD files (PCL ASCII, binary, binary_compressed).
#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>

#include "readers_support.h"

namespace hmr {
namespace {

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

}  // namespace
}  // namespace hmr

namespace hmr {
namespace {

// The SUSTechPOINTS example frame as that tool wrote it: padding fields named `_`, one with
// COUNT 0, and bytes after the points. PCL reads it (dropping the COUNT 0 field); so do we, to
// the same points and intensities, with the tool's labels from label/.
TEST(RealData, SustechPointsFrameReadsAsPclReadsIt) {
  HMR_SKIP_WITHOUT_REAL_DATA();
  const std::filesystem::path scene = test::realDataDir() / "sustechpoints";
  const std::filesystem::path pcd = scene / "lidar" / "000950.pcd";
  const Frame frame = registry().read(pcd);
  EXPECT_EQ(frame.reader, "pcd");
  pcl::PointCloud<pcl::PointXYZI> pc;
  ASSERT_EQ(pcl::io::loadPCDFile(pcd.string(), pc), 0);
  ASSERT_EQ(pc.size(), 68242u);
  ASSERT_EQ(frame.cloud.size() + frame.dropped_non_finite, pc.size());
  std::size_t k = 0, compared = 0;
  for (const auto& q : pc) {
    if (!std::isfinite(q.x) || !std::isfinite(q.y) || !std::isfinite(q.z)) continue;
    const Eigen::Vector3d p = frame.cloud.origin + frame.cloud.points[k].cast<double>();
    ASSERT_NEAR(p.x(), q.x, 1e-5) << "point " << k;
    ASSERT_NEAR(p.y(), q.y, 1e-5) << "point " << k;
    ASSERT_NEAR(p.z(), q.z, 1e-5) << "point " << k;
    ASSERT_EQ(frame.cloud.intensity[k], q.intensity) << "point " << k;
    ++k, ++compared;
  }
  EXPECT_EQ(compared, frame.cloud.size());
  // 6 Pedestrian and 3 Rider boxes, ids from the tool's obj_id.
  ASSERT_EQ(frame.persons.size(), 9u);
  EXPECT_EQ(frame.persons[0].id, 5);
  ASSERT_TRUE(frame.persons[0].box.has_value());
  // The scene folder is a dataset layout with the same frame.
  std::string layout;
  const std::vector<FrameRef> refs = enumerateFrames(scene, &layout);
  EXPECT_EQ(layout, "sustechpoints");
  ASSERT_EQ(refs.size(), 1u);
  Frame again = registry().read(refs[0].cloud);
  refs[0].annotate(again);
  EXPECT_EQ(again.persons.size(), 9u);
  EXPECT_EQ(refs[0].id, "000950");
}

TEST(PcdReader, CountZeroFieldsAreDroppedAndBadSustechLabelsNamed) {
  test::TempDir dir;
  // x y z, a COUNT 0 padding field, then intensity: 16 bytes a point, 8 bytes left over.
  std::string bytes =
      "VERSION 0.7\nFIELDS x y z _ intensity\nSIZE 4 4 4 1 4\nTYPE F F F U F\nCOUNT 1 1 1 0 1\n"
      "WIDTH 2\nHEIGHT 1\nPOINTS 2\nDATA binary\n";
  for (const float p : {1.f, 2.f, 3.f, 0.5f, 4.f, 5.f, 6.f, 0.25f})
    bytes.append(reinterpret_cast<const char*>(&p), 4);
  bytes.append(8, '\0');
  std::filesystem::create_directories(dir / "s" / "lidar");
  std::filesystem::create_directories(dir / "s" / "label");
  test::writeText(dir / "s" / "lidar" / "1.pcd", bytes);
  const Frame f = registry().read(dir / "s" / "lidar" / "1.pcd");
  ASSERT_EQ(f.cloud.size(), 2u);
  EXPECT_EQ(f.cloud.points[1], Eigen::Vector3f(4, 5, 6));
  EXPECT_EQ(f.cloud.intensity[1], 0.25f);
  EXPECT_TRUE(f.persons.empty()) << "no label file: no persons";
  const auto label = dir / "s" / "label" / "1.json";
  test::writeText(label, R"([{"obj_type": "Car", "psr": {}}, {"obj_type": "Pedestrian",
    "obj_id": "3", "psr": {"position": {"x": 1, "y": 2, "z": 0.9},
    "scale": {"x": 0.5, "y": 0.6, "z": 1.7}, "rotation": {"x": 0, "y": 0, "z": 0.3}}}])");
  const Frame labelled = registry().read(dir / "s" / "lidar" / "1.pcd");
  ASSERT_EQ(labelled.persons.size(), 1u);
  EXPECT_EQ(labelled.persons[0].id, 3);
  EXPECT_NEAR(labelled.persons[0].box->yaw, 0.3, 1e-12);
  EXPECT_NEAR(labelled.persons[0].box->size.z(), 1.7, 1e-12);
  test::writeText(label, R"({"objects": []})");
  HMR_EXPECT_THROW_WITH(registry().read(dir / "s" / "lidar" / "1.pcd"), InputError,
                        "1.json: a SUSTechPOINTS label file is a JSON array of objects");
  test::writeText(label, R"([{"obj_type": "Rider", "psr": {"position": {"x": 1, "y": 2, "z": 0},
    "scale": {"x": 0.5, "y": 0, "z": 1.7}, "rotation": {"z": 0}}}])");
  HMR_EXPECT_THROW_WITH(registry().read(dir / "s" / "lidar" / "1.pcd"), InputError,
                        "1.json: [0]: key 'psr.scale' must be positive");
  test::writeText(label, R"([{"obj_type": "Pedestrian", "psr": {"position": {"x": 1}}}])");
  HMR_EXPECT_THROW_WITH(registry().read(dir / "s" / "lidar" / "1.pcd"), InputError, "1.json");
  // A COUNT above the limit is still refused.
  std::string big = bytes;
  big.replace(big.find("COUNT 1 1 1 0 1"), 15, "COUNT 1 1 1 5000 1");
  test::writeText(dir / "big.pcd", big);
  HMR_EXPECT_THROW_WITH(registry().read(dir / "big.pcd"), InputError,
                        "PCD field '_' has COUNT 5000 (0-4096)");
}

}  // namespace
}  // namespace hmr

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

// The readers: LAS files (versions 1.0-1.4), also those PDAL wrote.
#include "readers_support.h"

namespace hmr {
namespace {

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

}  // namespace
}  // namespace hmr

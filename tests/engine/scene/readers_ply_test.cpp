// The readers: PLY point clouds.
#include "readers_support.h"

namespace hmr {
namespace {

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

}  // namespace
}  // namespace hmr

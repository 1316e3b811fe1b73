// Resource bounds: a 10 M-point frame loads in bounded memory; 50 M-point files (sparse, so
// they cost no disk) are refused up front with a clear message, whatever the format. Loads run
// in a fresh process (load_frame) so that its peak memory is measured alone.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <array>
#include <cstdio>

#include "hmr/io/point_cloud.h"
#include "las_writer.h"
#include "test_util.h"

namespace hmr {
namespace {

struct Load {
  int status = -1;
  std::string output;
  double peak_mb = 0;
};

Load loadInFreshProcess(const std::filesystem::path& file) {
  Load r;
  FILE* pipe = popen((std::string(HMR_LOAD_FRAME) + " " + file.string() + " 2>&1").c_str(), "r");
  std::array<char, 4096> buf{};
  while (fgets(buf.data(), buf.size(), pipe) != nullptr) r.output += buf.data();
  r.status = WEXITSTATUS(pclose(pipe));
  const auto at = r.output.find("peak_rss_mb ");
  if (at != std::string::npos) r.peak_mb = std::stod(r.output.substr(at + 12));
  return r;
}

// A file of `size` bytes starting with `head`, the rest a hole (no disk blocks).
void sparseFile(const std::filesystem::path& path, const std::string& head, std::uint64_t size) {
  test::writeText(path, head);
  ASSERT_EQ(truncate(path.c_str(), static_cast<off_t>(size)), 0);
}

TEST(ResourceBounds, TenMillionPointsLoadInBoundedMemory) {
  test::TempDir dir;
  {
    PointCloud c;
    c.points.resize(10'000'000);
    c.intensity.resize(c.points.size());
    for (std::size_t i = 0; i < c.points.size(); ++i) {
      c.points[i] =
          Eigen::Vector3f(static_cast<float>(i % 1000), static_cast<float>(i / 1000 % 1000), 1);
      c.intensity[i] = 0.5f;
    }
    writePcd(dir / "big.pcd", c);
  }
  const Load r = loadInFreshProcess(dir / "big.pcd");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("points 10000000"), std::string::npos) << r.output;
  // Measured: a peak of 333 MB for 10 M points (about 33 bytes
  // a point: twice the 16 bytes of x y z intensity). The bound, 400 MB, allows 20% for
  // allocator and library versions; a second copy of the cloud (+160 MB) fails it.
#if defined(__SANITIZE_ADDRESS__)
  const double bound = 3000;  // AddressSanitizer's shadow memory and redzones come on top
#else
  const double bound = 400;
#endif
  EXPECT_LT(r.peak_mb, bound) << r.output;
  std::printf("  10 M points: peak %.0f MB\n", r.peak_mb);
}

TEST(ResourceBounds, FiftyMillionPointFilesAreRefusedUpFront) {
  test::TempDir dir;
  const std::uint64_t n = 50'000'000;
  const std::string pcd = "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH " +
                          std::to_string(n) + "\nHEIGHT 1\nPOINTS " + std::to_string(n) +
                          "\nDATA binary\n";
  sparseFile(dir / "huge.pcd", pcd, pcd.size() + 12 * n);
  const std::string ply = "ply\nformat binary_little_endian 1.0\nelement vertex " +
                          std::to_string(n) +
                          "\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
  sparseFile(dir / "huge.ply", ply, ply.size() + 12 * n);
  std::string bin(16, '\0');
  sparseFile(dir / "huge.bin", bin, 16 * n);
  const std::string las = test::lasFile(4, 6, 30, {}, n);
  sparseFile(dir / "huge.las", las, las.size() + 30 * n);
  for (const char* name : {"huge.pcd", "huge.ply", "huge.bin", "huge.las"}) {
    const Load r = loadInFreshProcess(dir / name);
    EXPECT_EQ(r.status, 1) << name << ": " << r.output;
    EXPECT_NE(r.output.find(std::string(name) + ": 50000000 points exceed the limit of 20000000"),
              std::string::npos)
        << r.output;
#if defined(__SANITIZE_ADDRESS__)
    EXPECT_LT(r.peak_mb, 600) << name << ": " << r.output;
#else
    EXPECT_LT(r.peak_mb, 150) << name << ": " << r.output;
#endif
  }
}

}  // namespace
}  // namespace hmr

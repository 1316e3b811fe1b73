// nuScenes LIDAR_TOP sweeps: `.pcd.bin` files of float32 x, y, z, intensity, ring index (five
// values a point, sensor frame, z up). The annotations come from a simple JSON export beside the
// sweep, `<name>.boxes.json` (hmr/frame/boxes.h).
#include <fmt/format.h>

#include <cmath>
#include <cstring>
#include <nlohmann/json.hpp>

#include "hmr/core/error.h"
#include "hmr/frame/boxes.h"
#include "hmr/frame/reader.h"

namespace hmr {
namespace {

class NuScenesReader final : public FrameReader {
 public:
  std::string name() const override { return "nuscenes"; }
  std::vector<std::string> extensions() const override { return {".bin"}; }
  int score(const std::filesystem::path& path, std::string_view head) const override {
    std::error_code ec;
    const auto size = std::filesystem::file_size(path, ec);
    if (ec || size == 0 || size % 20 != 0 || head.size() < 20) return 0;
    // Plausible records: coordinates within 1 km, intensity in [0, 255], and a ring index that
    // is a small whole number (what tells these from KITTI's four values a point).
    float first_ring = -1;
    bool rings_vary = false;
    for (std::size_t i = 0; i + 20 <= head.size() && i < 64 * 20; i += 20) {
      float p[5];
      std::memcpy(p, head.data() + i, 20);
      for (int k = 0; k < 3; ++k) {
        if (!std::isfinite(p[k]) || std::abs(p[k]) > 1000) return 0;
      }
      if (!(p[3] >= 0 && p[3] <= 255)) return 0;
      if (!(p[4] >= 0 && p[4] < 128 && p[4] == std::floor(p[4]))) return 0;
      if (first_ring < 0) first_ring = p[4];
      rings_vary = rings_vary || p[4] != first_ring;
    }
    // Above KITTI's 5 when it is clearly a sweep (the `.pcd.bin` name, or several rings in the
    // first points); below it when the bytes fit both (e.g. all zeros).
    const std::string name = path.filename().string();
    const bool pcd_bin = name.size() > 8 && name.compare(name.size() - 8, 8, ".pcd.bin") == 0;
    return pcd_bin || rings_vary ? 6 : 4;
  }
  Frame read(const std::filesystem::path& path, const ReadOptions& options) const override {
    const MappedFile m(path);
    if (m.size() % 20 != 0)
      throw InputError(fmt::format(
          "{}: {} bytes is not a whole number of 20-byte points (x, y, z, intensity, ring "
          "float32); the last point starts at offset {}",
          path.string(), m.size(), m.size() / 20 * 20));
    const std::size_t n = m.size() / 20;
    CloudBuilder b(path, n, options, true);
    for (std::size_t i = 0; i < n; ++i) {
      float p[5];
      std::memcpy(p, m.data() + 20 * i, 20);
      b.add(p[0], p[1], p[2], p[3]);
    }
    Frame frame = b.finish(name());
    const std::filesystem::path boxes = boxesJsonBeside(path);
    std::error_code ec;
    if (std::filesystem::is_regular_file(boxes, ec)) frame.persons = readBoxesJson(boxes);
    return frame;
  }
};

}  // namespace

void registerPlugin_nuscenes(ReaderRegistry& registry) {
  registry.add(std::make_unique<NuScenesReader>());
}

}  // namespace hmr

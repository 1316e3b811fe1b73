// LAS 1.0-1.4 point clouds, point data formats 0-10 (ASPRS LAS specification R15; 1.0 and 1.1
// share 1.2's 227-byte header layout, and 1.0's point data start signature 0xCCDD lies before
// the offset to point data). Written by hand: Debian has no maintained LAS library (liblas stops
// at 1.2, PDAL is not packaged). Every format starts a record with X, Y, Z (int32, scaled and
// offset by the header) and the intensity (uint16); the rest of the record is skipped.
// Compressed LAZ is refused by name.
//
// Exact coordinates: the cloud's origin is the centre of the header's bounds (offsets 179-226)
// rounded to whole metres when a coordinate there exceeds 1e4 m (georeferenced scans, e.g.
// 637,177.98 m easting), and points are stored relative to it, the difference taken in double:
// millimetres survive float. The header's offset is not used, as writers often leave it 0.
// Bounds that are missing, not finite or inverted leave the choice to CloudBuilder (the first
// point, rounded to metres).
#include <fmt/format.h>

#include <array>
#include <cmath>
#include <cstring>
#include <optional>

#include "hmr/core/error.h"
#include "hmr/frame/reader.h"

namespace hmr {
namespace {

// Minimum record length of point data formats 0-10.
constexpr std::array<int, 11> kMinRecordLength = {20, 28, 26, 34, 57, 63, 30, 36, 38, 59, 67};

// The origin for the cloud from the header's bounds (see the top of this file), or nullopt.
std::optional<Eigen::Vector3d> headerOrigin(const MappedFile& m) {
  Eigen::Vector3d lo, hi;
  for (int k = 0; k < 3; ++k) {
    const std::uint64_t at = 179 + 16 * static_cast<std::uint64_t>(k);
    hi[k] = m.get<double>(at, "the bounds");
    lo[k] = m.get<double>(at + 8, "the bounds");
  }
  if (!lo.allFinite() || !hi.allFinite() || (lo.array() > hi.array()).any()) return std::nullopt;
  const auto origin = automaticOrigin((lo + hi) / 2);
  if (!origin || origin->isZero()) return std::nullopt;
  return origin;
}

class LasReader final : public FrameReader {
 public:
  std::string name() const override { return "las"; }
  std::vector<std::string> extensions() const override { return {".las"}; }
  int score(const std::filesystem::path&, std::string_view head) const override {
    return head.rfind("LASF", 0) == 0 ? 10 : 0;
  }
  Frame read(const std::filesystem::path& path, const ReadOptions& options) const override {
    const MappedFile m(path);
    const std::string file = path.string();
    if (m.size() < 4 || std::memcmp(m.data(), "LASF", 4) != 0)
      throw InputError(file + ": not a LAS file (no 'LASF' signature at offset 0)");
    const auto major = m.get<std::uint8_t>(24, "the version major");
    const auto minor = m.get<std::uint8_t>(25, "the version minor");
    if (major != 1 || minor > 4)
      throw InputError(fmt::format("{}: LAS version {}.{} at offset 24 is not supported (1.0-1.4)",
                                   file, major, minor));
    const auto header_size = m.get<std::uint16_t>(94, "the header size");
    const auto data_offset = m.get<std::uint32_t>(96, "the offset to point data");
    const auto raw_format = m.get<std::uint8_t>(104, "the point data format");
    const auto record_length = m.get<std::uint16_t>(105, "the point record length");
    if (raw_format & 0x80)
      throw InputError(file +
                       ": compressed LAZ data (point format bit 7 at offset 104); "
                       "decompress it first, e.g. with laszip");
    const int format = raw_format & 0x3f;
    if (format > 10)
      throw InputError(
          fmt::format("{}: point data format {} at offset 104 is not 0-10", file, format));
    if (record_length < kMinRecordLength[static_cast<std::size_t>(format)])
      throw InputError(fmt::format(
          "{}: point record length {} at offset 105 is shorter than format {} needs ({})", file,
          record_length, format, kMinRecordLength[static_cast<std::size_t>(format)]));
    if (data_offset < header_size)
      throw InputError(
          fmt::format("{}: point data offset {} at offset 96 lies inside the {}-byte header", file,
                      data_offset, header_size));
    std::uint64_t count = m.get<std::uint32_t>(107, "the legacy point count");
    if (minor == 4 && header_size >= 375) {
      const auto count64 = m.get<std::uint64_t>(247, "the point count");
      if (count64 != 0) count = count64;
    }
    double scale[3], offset[3];
    for (int k = 0; k < 3; ++k) {
      scale[k] = m.get<double>(131 + 8 * static_cast<std::uint64_t>(k), "the scale factors");
      offset[k] = m.get<double>(155 + 8 * static_cast<std::uint64_t>(k), "the offsets");
      if (!std::isfinite(scale[k]) || scale[k] == 0 || !std::isfinite(offset[k]))
        throw InputError(fmt::format("{}: scale/offset of axis {} (offset {}) are not usable", file,
                                     "xyz"[k], 131 + 8 * k));
    }
    checkPointLimit(path, count, options.max_points);
    if (count > (m.size() - std::min<std::size_t>(data_offset, m.size())) / record_length)
      throw InputError(fmt::format(
          "{}: header says {} points of {} bytes from offset {}, but the file has only {} bytes",
          file, count, record_length, data_offset, m.size()));
    CloudBuilder b(path, static_cast<std::size_t>(count), options, true);
    if (const auto origin = headerOrigin(m)) b.setOrigin(*origin);
    for (std::uint64_t i = 0; i < count; ++i) {
      const std::uint64_t at = data_offset + i * record_length;
      const auto x = m.get<std::int32_t>(at, "X"), y = m.get<std::int32_t>(at + 4, "Y"),
                 z = m.get<std::int32_t>(at + 8, "Z");
      const auto intensity = m.get<std::uint16_t>(at + 12, "intensity");
      b.add(x * scale[0] + offset[0], y * scale[1] + offset[1], z * scale[2] + offset[2],
            intensity / 65535.0f);
    }
    return b.finish(name());
  }
};

}  // namespace

void registerPlugin_las(ReaderRegistry& registry) {
  registry.add(std::make_unique<LasReader>());
}

}  // namespace hmr

#pragma once
// A minimal LAS writer for tests and fuzz seeds (the project reads LAS but does not write it).
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

namespace hmr::test {

template <class T>
void putLe(std::string& bytes, T v, std::size_t at) {
  if (bytes.size() < at + sizeof(T)) bytes.resize(at + sizeof(T), '\0');
  std::memcpy(bytes.data() + at, &v, sizeof(T));
}

// A minimal LAS file: `version_minor` 2 or 4, point format `format`, points in metres.
inline std::string lasFile(int version_minor, int format, int record_length,
                           const std::vector<std::array<double, 3>>& pts,
                           std::uint64_t claimed = 0) {
  const std::uint16_t header_size = version_minor == 4 ? 375 : 227;
  std::string b(header_size, '\0');
  std::memcpy(b.data(), "LASF", 4);
  putLe<std::uint8_t>(b, 1, 24);
  putLe<std::uint8_t>(b, static_cast<std::uint8_t>(version_minor), 25);
  putLe<std::uint16_t>(b, header_size, 94);
  putLe<std::uint32_t>(b, header_size, 96);
  putLe<std::uint8_t>(b, static_cast<std::uint8_t>(format), 104);
  putLe<std::uint16_t>(b, static_cast<std::uint16_t>(record_length), 105);
  const std::uint64_t n = claimed > 0 ? claimed : pts.size();
  putLe<std::uint32_t>(b, version_minor == 4 ? 0 : static_cast<std::uint32_t>(n), 107);
  for (int k = 0; k < 3; ++k) {
    putLe<double>(b, 0.001, 131 + 8 * static_cast<std::size_t>(k));
    putLe<double>(b, k == 2 ? -2.0 : 100.0, 155 + 8 * static_cast<std::size_t>(k));
  }
  if (version_minor == 4) putLe<std::uint64_t>(b, n, 247);
  for (const auto& p : pts) {
    std::string rec(static_cast<std::size_t>(record_length), '\0');
    for (int k = 0; k < 3; ++k) {
      const double off = k == 2 ? -2.0 : 100.0;
      putLe<std::int32_t>(
          rec,
          static_cast<std::int32_t>(std::lround((p[static_cast<std::size_t>(k)] - off) / 0.001)),
          4 * static_cast<std::size_t>(k));
    }
    putLe<std::uint16_t>(rec, 65535, 12);
    b += rec;
  }
  return b;
}

}  // namespace hmr::test

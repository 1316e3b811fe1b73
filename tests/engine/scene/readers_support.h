#pragma once
// What the reader tests share: the built-in readers' registry.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstring>
#include <iostream>
#include <limits>
#include <nlohmann/json.hpp>

#include "builtin_readers_env.h"
#include "fixtures.h"
#include "hmr/core/error.h"
#include "hmr/frame/reader.h"
#include "hmr/io/json_file.h"
#include "hmr/io/point_cloud.h"
#include "las_writer.h"
#include "shared_dirs.h"
#include "test_util.h"

namespace hmr {

inline const ReaderRegistry& registry() {
  return ReaderRegistry::global();
}

// A PCD header of x y z floats with these POINTS, WIDTH and DATA values (HEIGHT 1).
inline std::string pcdHeader(const std::string& points, const std::string& width,
                             const std::string& data) {
  return "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH " + width +
         "\nHEIGHT 1\nPOINTS " + points + "\nDATA " + data + "\n";
}

// A KITTI velodyne scan: x y z reflectance as float32, 16 bytes a point.
inline void writeKittiScan(const std::filesystem::path& file,
                           const std::vector<std::array<float, 4>>& pts) {
  std::string bytes;
  for (const auto& p : pts) bytes.append(reinterpret_cast<const char*>(p.data()), 16);
  test::writeText(file, bytes);
}

}  // namespace hmr

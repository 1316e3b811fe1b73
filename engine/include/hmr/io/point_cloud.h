#pragma once
// Point clouds and PCD files (through PCL). Coordinates in metres in the sensor frame unless a
// caller says otherwise. `label` is optional (empty or one per point): 0 background, k > 0 the
// k-th annotated object.
// writePcd writes binary PCD atomically with fields x y z intensity [label]; readPcd reads any
// PCD that PCL reads (ascii, binary, binary_compressed) with fields x y z [intensity] [label].
// Errors: hmr::InputError naming the file; hmr::IoError when writing fails.
#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <vector>

namespace hmr {

struct PointCloud {
  std::vector<Eigen::Vector3f> points;
  std::vector<float> intensity;      // empty or one per point
  std::vector<std::uint32_t> label;  // empty or one per point
  std::size_t size() const { return points.size(); }
};

void writePcd(const std::filesystem::path& path, const PointCloud& cloud);
PointCloud readPcd(const std::filesystem::path& path);

}  // namespace hmr

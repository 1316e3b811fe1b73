#pragma once
// Point clouds and PCD files (through PCL). Coordinates in metres in the sensor frame unless a
// caller says otherwise. `label` is optional (empty or one per point): 0 background, k > 0 the
// k-th annotated object.
// writePcd writes binary PCD atomically (header from PCL) with fields x y z intensity [label] and
// the cloud's origin as the VIEWPOINT translation (identity rotation), so a written cloud reads
// back with the same origin; other tools see the relative points and the viewpoint.
// readPcd reads ascii, binary and binary_compressed PCD with fields x y z [intensity] [label] of
// any PCD type: the header is checked against the file first (counts, sizes, types), data
// decoded here, LZF by PCL. A VIEWPOINT with identity rotation gives the origin (its translation;
// the stored points are relative to it); a rotated viewpoint is ignored (points read as stored).
// Without one, large coordinates get an automatic origin (automaticOrigin, from the first point),
// so double fields keep millimetres. Values beyond float's range read as infinity; points are
// returned as stored (NaN included). Errors: hmr::InputError naming the file and offset or line;
// a cloud over `max_points` is refused before anything is allocated.
#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <vector>

namespace hmr {

// The engine's one point-cloud type. `points` is float N x 3, contiguous (Eigen::Vector3f has no
// padding), so libtorch (from_blob(data(), {N, 3})) and VTK (vtkFloatArray::SetArray) use it
// without copying. Points are relative to `origin` (double precision): georeferenced scans
// (coordinates near 637,177.98 m) keep millimetres, which float alone would quantise to 6 cm.
// The file's own coordinates of point i are origin + points[i].
struct PointCloud {
  std::vector<Eigen::Vector3f> points;
  std::vector<float> intensity;      // empty or one per point
  std::vector<std::uint32_t> label;  // empty or one per point
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  std::size_t size() const { return points.size(); }
  bool empty() const { return points.empty(); }
  const float* data() const { return points.empty() ? nullptr : points.front().data(); }
  float* data() { return points.empty() ? nullptr : points.front().data(); }
};
static_assert(sizeof(Eigen::Vector3f) == 3 * sizeof(float), "points must be float N x 3");

void writePcd(const std::filesystem::path& path, const PointCloud& cloud);
PointCloud readPcd(const std::filesystem::path& path, std::uint64_t max_points = 20'000'000);

// Throws InputError naming the file when `count` points exceed `max_points` (every reader's one
// point limit; frame readers pass ReadOptions::max_points).
void checkPointLimit(const std::filesystem::path& path, std::uint64_t count,
                     std::uint64_t max_points);

// From this magnitude (metres) on, float's step is about 1 mm (0.98 mm from 8192 m, 1.95 mm from
// 16384 m), so clouds with such coordinates get an origin.
inline constexpr double kAutomaticOriginAbove = 1e4;

// The origin for a cloud whose first point is `p` (file coordinates), for files that give none:
// `p` rounded to whole metres when a coordinate's magnitude exceeds kAutomaticOriginAbove, else
// zero. No decision (nullopt) for a point that is not finite or beyond 1e9 m (no real scan is
// there: such a point must not pull the origin away from the others).
std::optional<Eigen::Vector3d> automaticOrigin(const Eigen::Vector3d& p);

}  // namespace hmr

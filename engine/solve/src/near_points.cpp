#include "hmr/solve/near_points.h"

#include <cmath>
#include <cstdint>
#include <unordered_map>

namespace hmr {

std::vector<char> nearVertices(const std::vector<Eigen::Vector3f>& points, const Points3& vertices,
                               double radius) {
  std::vector<char> near(points.size(), 0);
  if (points.empty() || vertices.rows() == 0 || !(radius > 0)) return near;
  const auto key = [&](const Eigen::Vector3d& p, int dx, int dy, int dz) {
    const auto q = [&](double v, int d) {
      return static_cast<std::uint64_t>(static_cast<std::int64_t>(std::floor(v / radius)) + d +
                                        (1 << 20));
    };
    return (q(p.x(), dx) << 42) ^ (q(p.y(), dy) << 21) ^ q(p.z(), dz);
  };
  std::unordered_map<std::uint64_t, std::vector<int>> grid;
  for (Eigen::Index v = 0; v < vertices.rows(); ++v)
    grid[key(vertices.row(v).transpose(), 0, 0, 0)].push_back(static_cast<int>(v));
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector3d p = points[i].cast<double>();
    bool hit = false;
    for (int dx = -1; dx <= 1 && !hit; ++dx)
      for (int dy = -1; dy <= 1 && !hit; ++dy)
        for (int dz = -1; dz <= 1 && !hit; ++dz) {
          const auto it = grid.find(key(p, dx, dy, dz));
          if (it == grid.end()) continue;
          for (const int v : it->second) {
            if ((vertices.row(v).transpose() - p).squaredNorm() <= radius * radius) {
              hit = true;
              break;
            }
          }
        }
    near[i] = hit ? 1 : 0;
  }
  return near;
}

}  // namespace hmr

#pragma once
// Simulated LiDAR returns: one ray per (beam, azimuth step) of a sensor, cast into a RayScene.
// Occlusion comes from the ray casting itself. Points are in the sensor frame (x forward,
// y left, z up, metres). Deterministic for a seed, whatever the thread count (every ray draws
// its noise from a hash of the seed and its index).
#include <Eigen/Geometry>
#include <cstdint>
#include <vector>

#include "hmr/core/executor.h"
#include "hmr/core/random.h"
#include "hmr/io/point_cloud.h"
#include "hmr/sim/ray_scene.h"
#include "hmr/sim/sensor.h"

namespace hmr {

struct LidarScan {
  PointCloud cloud;         // sensor frame; intensity in [0, 1]
  std::vector<int> object;  // per point: RayScene object hit
  std::vector<int> beam;    // per point
  std::size_t size() const { return cloud.size(); }
};

struct ScanOptions {
  bool noise = true;  // range noise and dropout
  // Azimuth window in the sensor frame, degrees (a person crop needs only its own window).
  double azimuth_min_deg = -180.0;
  double azimuth_max_deg = 180.0;
  double elevation_min_deg = -90.0;
  double elevation_max_deg = 90.0;
  Executor* executor = nullptr;     // beams in parallel on this pool; null: on the calling thread
  std::vector<float> reflectivity;  // per object (default 0.5)
};

LidarScan scanScene(const RayScene& scene, const SensorModel& sensor,
                    const Eigen::Isometry3d& world_from_sensor, std::uint64_t seed,
                    const ScanOptions& options = {});

}  // namespace hmr

#include "hmr/sim/lidar.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace hmr {

LidarScan scanScene(const RayScene& scene, const SensorModel& sensor,
                    const Eigen::Isometry3d& world_from_sensor, std::uint64_t seed,
                    const ScanOptions& options) {
  const double deg = std::numbers::pi / 180.0;
  const int steps = sensor.azimuthSteps();
  const double step_deg = 360.0 / steps;
  // Azimuth steps inside the window (indices may wrap around 360 degrees).
  const int first = static_cast<int>(std::floor(options.azimuth_min_deg / step_deg));
  const int last = static_cast<int>(std::ceil(options.azimuth_max_deg / step_deg));
  const int count = std::min(steps, std::max(0, last - first + 1));
  std::vector<int> beams;
  for (int b = 0; b < sensor.numBeams(); ++b) {
    const double e = sensor.elevation_deg[static_cast<std::size_t>(b)];
    if (e >= options.elevation_min_deg && e <= options.elevation_max_deg) beams.push_back(b);
  }
  const Eigen::Matrix3f rot = world_from_sensor.linear().cast<float>();
  const Eigen::Vector3f origin = world_from_sensor.translation().cast<float>();
  const Eigen::Matrix3f sensor_from_world_rot = rot.transpose();
  // One part per beam, merged in beam order: the output does not depend on the thread count.
  std::vector<LidarScan> parts(beams.size());
  auto work = [&](std::size_t bi) {
    {
      LidarScan& out = parts[bi];
      const int b = beams[bi];
      const double e = sensor.elevation_deg[static_cast<std::size_t>(b)] * deg;
      for (int k = 0; k < count; ++k) {
        const int s = ((first + k) % steps + steps) % steps;
        const double a = s * step_deg * deg;
        const Eigen::Vector3f d_sensor(static_cast<float>(std::cos(e) * std::cos(a)),
                                       static_cast<float>(std::cos(e) * std::sin(a)),
                                       static_cast<float>(std::sin(e)));
        const Eigen::Vector3f d = rot * d_sensor;
        const RayHit hit = scene.cast(origin, d, static_cast<float>(sensor.min_range_m),
                                      static_cast<float>(sensor.max_range_m));
        if (!hit.hit) continue;
        double range = hit.distance;
        if (options.noise) {
          const std::uint64_t h = mixSeed(
              seed, static_cast<std::uint64_t>(b) * 1000003ULL + static_cast<std::uint64_t>(s));
          const double u1 = std::max(unitFromBits(h), 1e-300), u2 = unitFromBits(mixSeed(h, 1)),
                       u3 = unitFromBits(mixSeed(h, 2));
          const double rel = range / sensor.max_range_m, graze = 1.0 - hit.cos_incidence;
          const double p_drop = sensor.dropout + sensor.dropout_far * rel * rel +
                                sensor.dropout_grazing * graze * graze;
          if (u3 < p_drop) continue;
          range += sensor.range_noise_m * std::sqrt(-2 * std::log(u1)) *
                   std::cos(2 * std::numbers::pi * u2);
        }
        const float refl =
            hit.object >= 0 && static_cast<std::size_t>(hit.object) < options.reflectivity.size()
                ? options.reflectivity[static_cast<std::size_t>(hit.object)]
                : 0.5f;
        out.cloud.points.push_back(sensor_from_world_rot * (d * static_cast<float>(range)));
        out.cloud.intensity.push_back(std::clamp(
            refl * hit.cos_incidence * static_cast<float>(std::exp(-range / 200.0)), 0.0f, 1.0f));
        out.object.push_back(hit.object);
        out.beam.push_back(b);
      }
    }
  };
  if (options.executor == nullptr) {
    for (std::size_t bi = 0; bi < beams.size(); ++bi) work(bi);
  } else {
    options.executor->parallelFor(beams.size(), work);
  }
  LidarScan all;
  for (auto& p : parts) {
    all.cloud.points.insert(all.cloud.points.end(), p.cloud.points.begin(), p.cloud.points.end());
    all.cloud.intensity.insert(all.cloud.intensity.end(), p.cloud.intensity.begin(),
                               p.cloud.intensity.end());
    all.object.insert(all.object.end(), p.object.begin(), p.object.end());
    all.beam.insert(all.beam.end(), p.beam.begin(), p.beam.end());
  }
  return all;
}

}  // namespace hmr

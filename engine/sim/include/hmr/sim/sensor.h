#pragma once
// Spinning LiDAR sensor models for simulation.
//
// Sensor frame: x forward, y left, z up (metres); beam k at azimuth a points along
// (cos e_k cos a, cos e_k sin a, sin e_k). The sensor sits `mount_height_m` above the ground,
// tilted by pitch and roll (world_from_sensor). Each return gets Gaussian range noise, and is
// dropped with probability dropout + dropout_far (r / max_range)^2 + dropout_grazing (1 - cos i)^2
// (i the incidence angle).
//
// JSON definition (all keys but "elevations_deg" or "beams" optional; other keys are refused):
//   {"name": "my-sensor", "elevations_deg": [2.0, 1.6, ...] | "beams": {"count": 32,
//    "min_deg": -25, "max_deg": 15}, "azimuth_step_deg": 0.2, "min_range_m": 0.5,
//    "max_range_m": 100, "mount_height_m": 1.8, "mount_pitch_deg": 0, "mount_roll_deg": 0,
//    "range_noise_m": 0.02, "dropout": 0.02, "dropout_far": 0.2, "dropout_grazing": 0.3}
#include <Eigen/Geometry>
#include <filesystem>
#include <nlohmann/json_fwd.hpp>
#include <random>
#include <string>
#include <vector>

namespace hmr {

struct SensorModel {
  std::string name;
  std::vector<double> elevation_deg;  // one per beam
  double azimuth_step_deg = 0.2;
  double min_range_m = 0.5;
  double max_range_m = 100.0;
  double mount_height_m = 1.73;
  double mount_pitch_deg = 0.0;
  double mount_roll_deg = 0.0;
  double range_noise_m = 0.02;
  double dropout = 0.02;
  double dropout_far = 0.2;
  double dropout_grazing = 0.3;

  // "" when valid, else what is wrong, naming the field by its JSON key (hmr/core/error.h).
  std::string Check() const;
  bool operator==(const SensorModel&) const = default;
  int numBeams() const { return static_cast<int>(elevation_deg.size()); }
  int azimuthSteps() const;
  // The sensor's pose above the ground origin (world z up, ground at z = 0).
  Eigen::Isometry3d worldFromSensor() const;
};

// Built-in sensors: "hdl64e" (Velodyne HDL-64E, KITTI), "vlp16", "vls128", "waymo64".
std::vector<std::string> builtinSensorNames();
// A built-in by name; throws hmr::InputError listing the valid names.
SensorModel builtinSensor(const std::string& name);
// A spinning LiDAR drawn at random, so that training sees no sensor as special: 16 to 128
// beams in one of four layouts (uniform; a dense band near the horizon; spacing growing with
// depression, as on Waymo's; two blocks, as on the HDL-64E), the top beam at -1..+22 deg and
// the lowest at -10..-30 deg, azimuth step 0.08..0.4 deg, mount height 1.4..2.5 m, pitch
// +-3 deg, roll +-2 deg, range noise 1..4 cm, dropout 0..10%. Deterministic for `rng`.
SensorModel randomSensor(std::mt19937_64& rng);
// Ring-wise dropout: each beam removed with probability `fraction` (at least one kept).
void dropBeams(SensorModel& sensor, double fraction, std::mt19937_64& rng);

SensorModel sensorFromJson(const nlohmann::json& json, const std::string& what);
nlohmann::json sensorToJson(const SensorModel& sensor);
// `name_or_path`: a built-in name, or a JSON sensor file.
SensorModel loadSensor(const std::string& name_or_path);

}  // namespace hmr

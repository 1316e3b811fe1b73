#include "hmr/sim/sensor.h"

#include <fmt/format.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <numbers>

#include "hmr/core/error.h"
#include "hmr/io/json_file.h"

namespace hmr {
namespace {

std::vector<double> linspace(double from, double to, int n) {
  std::vector<double> v(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i)
    v[static_cast<std::size_t>(i)] = n == 1 ? from : from + (to - from) * i / (n - 1);
  return v;
}

std::string validNames() {
  std::string s;
  for (const auto& n : builtinSensorNames()) s += (s.empty() ? "" : ", ") + n;
  return s;
}

}  // namespace

bool SensorModel::Check() const {
  auto fail = [&](const std::string& field, const std::string& why) {
    throw InputError(fmt::format("sensor '{}': {} {}", name, field, why));
  };
  if (elevation_deg.empty()) fail("elevations_deg", "is empty");
  for (const double e : elevation_deg) {
    if (!std::isfinite(e) || e < -89 || e > 89)
      fail("elevations_deg", fmt::format("holds {} (must lie in [-89, 89])", e));
  }
  if (!(azimuth_step_deg > 0.001 && azimuth_step_deg <= 10))
    fail("azimuth_step_deg", "must lie in (0.001, 10]");
  if (!(min_range_m >= 0 && max_range_m > min_range_m && max_range_m <= 1000))
    fail("min/max_range_m", "must satisfy 0 <= min < max <= 1000");
  if (!(mount_height_m >= 0 && mount_height_m < 10)) fail("mount_height_m", "must lie in [0, 10)");
  if (!(range_noise_m >= 0 && range_noise_m < 1)) fail("range_noise_m", "must lie in [0, 1)");
  for (const double p : {dropout, dropout_far, dropout_grazing}) {
    if (!(p >= 0 && p <= 1)) fail("dropout", "probabilities must lie in [0, 1]");
  }
  return true;
}

int SensorModel::azimuthSteps() const {
  return static_cast<int>(std::lround(360.0 / azimuth_step_deg));
}

Eigen::Isometry3d SensorModel::worldFromSensor() const {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.translation() = Eigen::Vector3d(0, 0, mount_height_m);
  const double deg = std::numbers::pi / 180.0;
  t.linear() = (Eigen::AngleAxisd(mount_roll_deg * deg, Eigen::Vector3d::UnitX()) *
                Eigen::AngleAxisd(mount_pitch_deg * deg, Eigen::Vector3d::UnitY()))
                   .toRotationMatrix();
  return t;
}

std::vector<std::string> builtinSensorNames() {
  return {"hdl64e", "vlp16", "vls128", "waymo64"};
}

SensorModel builtinSensor(const std::string& name) {
  SensorModel s;
  s.name = name;
  if (name == "hdl64e") {
    // Upper block: 32 beams from +2 to -8.33 deg (1/3 deg); lower block: 32 from -8.83 to -24.33.
    s.elevation_deg = linspace(2.0, 2.0 - 31.0 / 3.0, 32);
    const auto lower = linspace(-8.83, -24.33, 32);
    s.elevation_deg.insert(s.elevation_deg.end(), lower.begin(), lower.end());
    s.azimuth_step_deg = 0.08;
    s.max_range_m = 120;
    s.mount_height_m = 1.73;
    s.range_noise_m = 0.02;
  } else if (name == "vlp16") {
    s.elevation_deg = linspace(15, -15, 16);
    s.azimuth_step_deg = 0.2;
    s.max_range_m = 100;
    s.mount_height_m = 1.8;
    s.range_noise_m = 0.03;
  } else if (name == "vls128") {
    // 128 beams over +15 to -25 deg, denser (0.11 deg) within -5..+3 deg as on the VLS-128.
    const auto centre = linspace(3.0, -5.0, 72);
    const auto top = linspace(15.0, 3.4, 16);
    const auto bottom = linspace(-5.4, -25.0, 40);
    s.elevation_deg = top;
    s.elevation_deg.insert(s.elevation_deg.end(), centre.begin(), centre.end());
    s.elevation_deg.insert(s.elevation_deg.end(), bottom.begin(), bottom.end());
    s.azimuth_step_deg = 0.2;
    s.max_range_m = 200;
    s.mount_height_m = 1.9;
    s.range_noise_m = 0.03;
  } else if (name == "waymo64") {
    // 64 beams from +2.4 to -17.6 deg, denser near the horizon (quadratic spacing).
    for (int i = 0; i < 64; ++i) {
      const double u = i / 63.0;
      s.elevation_deg.push_back(2.4 - 20.0 * (0.55 * u + 0.45 * u * u));
    }
    s.azimuth_step_deg = 360.0 / 2650.0;
    s.max_range_m = 75;
    s.mount_height_m = 2.2;
    s.range_noise_m = 0.02;
  } else {
    throw InputError(
        fmt::format("unknown sensor '{}' (built-in sensors: {}; or give a JSON sensor file)", name,
                    validNames()));
  }
  s.Check();
  return s;
}

SensorModel sensorFromJson(const nlohmann::json& j, const std::string& what) {
  if (!j.is_object()) throw InputError(what + ": a sensor definition must be a JSON object");
  SensorModel s;
  withJsonErrors(what, [&] {
    s.name = j.value("name", std::filesystem::path(what).stem().string());
    if (j.contains("elevations_deg")) {
      s.elevation_deg = j.at("elevations_deg").get<std::vector<double>>();
    } else if (j.contains("beams")) {
      const auto& b = j.at("beams");
      const int n = jsonInt(b.at("count"), what + ": key 'beams.count'");
      if (n < 1 || n > 1024)
        throw InputError(fmt::format("{}: beams.count {} must lie in [1, 1024]", what, n));
      s.elevation_deg = linspace(b.at("max_deg").get<double>(), b.at("min_deg").get<double>(), n);
    } else {
      throw InputError(what + ": the sensor needs \"elevations_deg\" or \"beams\"");
    }
    s.azimuth_step_deg = j.value("azimuth_step_deg", s.azimuth_step_deg);
    s.min_range_m = j.value("min_range_m", s.min_range_m);
    s.max_range_m = j.value("max_range_m", s.max_range_m);
    s.mount_height_m = j.value("mount_height_m", s.mount_height_m);
    s.mount_pitch_deg = j.value("mount_pitch_deg", s.mount_pitch_deg);
    s.mount_roll_deg = j.value("mount_roll_deg", s.mount_roll_deg);
    s.range_noise_m = j.value("range_noise_m", s.range_noise_m);
    s.dropout = j.value("dropout", s.dropout);
    s.dropout_far = j.value("dropout_far", s.dropout_far);
    s.dropout_grazing = j.value("dropout_grazing", s.dropout_grazing);
  });
  try {
    s.Check();
  } catch (const InputError& e) {
    throw InputError(what + ": " + e.what());
  }
  return s;
}

nlohmann::json sensorToJson(const SensorModel& s) {
  return {{"name", s.name},
          {"elevations_deg", s.elevation_deg},
          {"azimuth_step_deg", s.azimuth_step_deg},
          {"min_range_m", s.min_range_m},
          {"max_range_m", s.max_range_m},
          {"mount_height_m", s.mount_height_m},
          {"mount_pitch_deg", s.mount_pitch_deg},
          {"mount_roll_deg", s.mount_roll_deg},
          {"range_noise_m", s.range_noise_m},
          {"dropout", s.dropout},
          {"dropout_far", s.dropout_far},
          {"dropout_grazing", s.dropout_grazing}};
}

SensorModel loadSensor(const std::string& name_or_path) {
  std::error_code ec;
  if (std::filesystem::is_regular_file(name_or_path, ec))
    return sensorFromJson(readJsonFile(name_or_path), name_or_path);
  if (name_or_path.find('/') != std::string::npos ||
      name_or_path.find(".json") != std::string::npos) {
    throw InputError(fmt::format("sensor file '{}' does not exist (built-in sensors: {})",
                                 name_or_path, validNames()));
  }
  return builtinSensor(name_or_path);
}

}  // namespace hmr

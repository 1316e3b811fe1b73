#include "hmr/sim/sensor.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <nlohmann/json.hpp>
#include <numbers>

#include "hmr/core/error.h"
#include "hmr/core/random.h"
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

std::string SensorModel::Check() const {
  OptionCheck c;
  c.require(!elevation_deg.empty(), "elevations_deg", "hold at least one beam",
            static_cast<double>(elevation_deg.size()));
  for (std::size_t i = 0; i < elevation_deg.size(); ++i) {
    const double e = elevation_deg[i];
    c.require(std::isfinite(e) && e >= -89 && e <= 89, fmt::format("elevations_deg[{}]", i),
              "lie in [-89, 89]", e);
  }
  return c
      .require(azimuth_step_deg > 0.001 && azimuth_step_deg <= 10, "azimuth_step_deg",
               "lie in (0.001, 10]", azimuth_step_deg)
      .require(min_range_m >= 0, "min_range_m", "be >= 0", min_range_m)
      .require(max_range_m > min_range_m && max_range_m <= 1000, "max_range_m",
               fmt::format("lie in (min_range_m = {}, 1000]", min_range_m), max_range_m)
      .require(mount_height_m >= 0 && mount_height_m < 10, "mount_height_m", "lie in [0, 10)",
               mount_height_m)
      .require(range_noise_m >= 0 && range_noise_m < 1, "range_noise_m", "lie in [0, 1)",
               range_noise_m)
      .require(dropout >= 0 && dropout <= 1, "dropout", "lie in [0, 1]", dropout)
      .require(dropout_far >= 0 && dropout_far <= 1, "dropout_far", "lie in [0, 1]", dropout_far)
      .require(dropout_grazing >= 0 && dropout_grazing <= 1, "dropout_grazing", "lie in [0, 1]",
               dropout_grazing)
      .problem();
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
  requireValid(s.Check(), fmt::format("sensor '{}'", name));
  return s;
}

SensorModel randomSensor(std::mt19937_64& rng) {
  constexpr std::array<int, 7> kBeams = {16, 32, 32, 40, 64, 64, 128};
  SensorModel s;
  s.name = "random";
  const int n = kBeams[rng() % kBeams.size()];
  const double top = uniformIn(rng, -1, 22), bottom = uniformIn(rng, -30, -10);
  const double span = top - bottom;
  switch (rng() % 4) {
    case 0:  // uniform
      s.elevation_deg = linspace(top, bottom, n);
      break;
    case 1: {  // a band of half the beams near the horizon
      const double hi = uniformIn(rng, std::min(top, 1.0), std::min(top, 4.0));
      const double lo = std::max(bottom + 1, hi - uniformIn(rng, 4, 10));
      const int band = n / 2, above = std::max(1, n / 8);
      s.elevation_deg = linspace(top, hi, above);
      const auto middle = linspace(hi - 0.1, lo, band);
      const auto below = linspace(lo - 0.3, bottom, n - band - above);
      s.elevation_deg.insert(s.elevation_deg.end(), middle.begin(), middle.end());
      s.elevation_deg.insert(s.elevation_deg.end(), below.begin(), below.end());
      break;
    }
    case 2: {  // spacing growing downwards
      const double a = uniformIn(rng, 0.3, 0.8);
      for (int i = 0; i < n; ++i) {
        const double u = n == 1 ? 0 : static_cast<double>(i) / (n - 1);
        s.elevation_deg.push_back(top - span * (a * u + (1 - a) * u * u));
      }
      break;
    }
    default: {  // two blocks, the upper one denser
      const double split = top - span * uniformIn(rng, 0.3, 0.5);
      const auto upper = linspace(top, split, n / 2);
      const auto lower = linspace(split - 0.5, bottom, n - n / 2);
      s.elevation_deg = upper;
      s.elevation_deg.insert(s.elevation_deg.end(), lower.begin(), lower.end());
      break;
    }
  }
  for (double& e : s.elevation_deg) e = std::clamp(e, -89.0, 89.0);
  s.azimuth_step_deg = uniformIn(rng, 0.08, 0.4);
  s.max_range_m = uniformIn(rng, 80, 200);
  s.mount_height_m = uniformIn(rng, 1.4, 2.5);
  s.mount_pitch_deg = uniformIn(rng, -3, 3);
  s.mount_roll_deg = uniformIn(rng, -2, 2);
  s.range_noise_m = uniformIn(rng, 0.01, 0.04);
  s.dropout = uniformIn(rng, 0, 0.1);
  requireValid(s.Check(), "random sensor");
  return s;
}

void dropBeams(SensorModel& sensor, double fraction, std::mt19937_64& rng) {
  std::vector<double> kept;
  for (const double e : sensor.elevation_deg) {
    if (unitFromBits(rng()) >= fraction) kept.push_back(e);
  }
  if (kept.empty()) kept.push_back(sensor.elevation_deg[rng() % sensor.elevation_deg.size()]);
  sensor.elevation_deg = std::move(kept);
}

namespace {

const JsonFields<SensorModel>& sensorFields() {
  static const JsonFields<SensorModel> fields =
      JsonFields<SensorModel>()
          .add("name", &SensorModel::name)
          .addCustom(
              "elevations_deg",
              [](const SensorModel& s, nlohmann::json& v) { v = s.elevation_deg; },
              [](const nlohmann::json& v, SensorModel& s, const std::string&, const std::string&) {
                s.elevation_deg = v.get<std::vector<double>>();
              })
          .addCustom(  // an input form only: `count` beams evenly from max_deg down to min_deg
              "beams", {},
              [](const nlohmann::json& b, SensorModel& s, const std::string& what,
                 const std::string& path) {
                if (!b.is_object())
                  throw InputError(fmt::format("{}: key 'beams' must be an object", what));
                rejectUnknownKeys(b, {"count", "min_deg", "max_deg"}, what, path);
                const int n = jsonInt(b.at("count"), what + ": key 'beams.count'");
                if (n < 1 || n > 1024)
                  throw InputError(
                      fmt::format("{}: beams.count {} must lie in [1, 1024]", what, n));
                s.elevation_deg =
                    linspace(b.at("max_deg").get<double>(), b.at("min_deg").get<double>(), n);
              })
          .add("azimuth_step_deg", &SensorModel::azimuth_step_deg)
          .add("min_range_m", &SensorModel::min_range_m)
          .add("max_range_m", &SensorModel::max_range_m)
          .add("mount_height_m", &SensorModel::mount_height_m)
          .add("mount_pitch_deg", &SensorModel::mount_pitch_deg)
          .add("mount_roll_deg", &SensorModel::mount_roll_deg)
          .add("range_noise_m", &SensorModel::range_noise_m)
          .add("dropout", &SensorModel::dropout)
          .add("dropout_far", &SensorModel::dropout_far)
          .add("dropout_grazing", &SensorModel::dropout_grazing);
  return fields;
}

}  // namespace

SensorModel sensorFromJson(const nlohmann::json& j, const std::string& what) {
  if (!j.is_object()) throw InputError(what + ": a sensor definition must be a JSON object");
  const bool elevations = j.contains("elevations_deg"), beams = j.contains("beams");
  if (elevations == beams) {
    throw InputError(what + (elevations ? ": give \"elevations_deg\" or \"beams\", not both"
                                        : ": the sensor needs \"elevations_deg\" or \"beams\""));
  }
  SensorModel s;
  s.name = std::filesystem::path(what).stem().string();
  withJsonErrors(what, [&] { sensorFields().read(j, s, what); });
  requireValid(s.Check(), what);
  return s;
}

nlohmann::json sensorToJson(const SensorModel& s) {
  nlohmann::json j;
  sensorFields().write(s, j);
  return j;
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

#include "hmr/sim/sensor.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "hmr/core/error.h"
#include "test_util.h"

namespace hmr {
namespace {

TEST(Sensor, BuiltinsMatchTheirSpecifications) {
  const SensorModel hdl = builtinSensor("hdl64e");
  EXPECT_EQ(hdl.numBeams(), 64);
  EXPECT_NEAR(hdl.elevation_deg.front(), 2.0, 1e-9);
  EXPECT_NEAR(hdl.elevation_deg.back(), -24.33, 1e-9);
  EXPECT_EQ(hdl.azimuthSteps(), 4500);
  EXPECT_EQ(builtinSensor("vlp16").numBeams(), 16);
  EXPECT_EQ(builtinSensor("vls128").numBeams(), 128);
  const SensorModel waymo = builtinSensor("waymo64");
  EXPECT_EQ(waymo.numBeams(), 64);
  EXPECT_EQ(waymo.azimuthSteps(), 2650);
  EXPECT_NEAR(waymo.elevation_deg.back(), -17.6, 1e-9);
  for (const auto& name : builtinSensorNames()) EXPECT_EQ(builtinSensor(name).Check(), "");
}

TEST(Sensor, UnknownNamesListTheValidOnes) {
  HMR_EXPECT_THROW_WITH(builtinSensor("hdl32"), InputError,
                        "unknown sensor 'hdl32' (built-in sensors: hdl64e, vlp16, vls128, waymo64");
  HMR_EXPECT_THROW_WITH(loadSensor("hdl32"), InputError, "built-in sensors: hdl64e");
  HMR_EXPECT_THROW_WITH(loadSensor("/no/such/sensor.json"), InputError,
                        "sensor file '/no/such/sensor.json' does not exist");
}

TEST(Sensor, JsonDefinitionsRoundTripAndAreChecked) {
  test::TempDir dir;
  const SensorModel a = builtinSensor("vlp16");
  test::writeText(dir / "s.json", sensorToJson(a).dump());
  const SensorModel b = loadSensor((dir / "s.json").string());
  EXPECT_EQ(b.elevation_deg, a.elevation_deg);
  EXPECT_EQ(b.azimuth_step_deg, a.azimuth_step_deg);
  test::writeText(dir / "beams.json",
                  R"({"name": "mine", "beams": {"count": 32, "min_deg": -30, "max_deg": 10}})");
  const SensorModel c = loadSensor((dir / "beams.json").string());
  EXPECT_EQ(c.numBeams(), 32);
  EXPECT_NEAR(c.elevation_deg.back(), -30, 1e-12);
  test::writeText(dir / "bad.json", R"({"elevations_deg": [1, 2], "azimuth_step_deg": -1})");
  HMR_EXPECT_THROW_WITH(loadSensor((dir / "bad.json").string()), InputError,
                        "azimuth_step_deg must lie in");
  test::writeText(dir / "none.json", R"({"name": "x"})");
  HMR_EXPECT_THROW_WITH(loadSensor((dir / "none.json").string()), InputError,
                        "needs \"elevations_deg\" or \"beams\"");
  test::writeText(dir / "type.json", R"({"elevations_deg": "many"})");
  HMR_EXPECT_THROW_WITH(loadSensor((dir / "type.json").string()), InputError,
                        "unexpected JSON structure");
}

}  // namespace
}  // namespace hmr

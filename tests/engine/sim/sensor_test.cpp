#include "hmr/sim/sensor.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <nlohmann/json.hpp>
#include <random>
#include <set>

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

TEST(Sensor, RandomSensorsSpanTheDocumentedRangesAndAreDeterministic) {
  std::mt19937_64 rng(11);
  std::set<int> beams;
  double min_top = 90, max_top = -90, min_bottom = 90, max_bottom = -90, min_h = 9, max_h = 0;
  bool non_uniform = false;
  for (int i = 0; i < 300; ++i) {
    const SensorModel s = randomSensor(rng);
    ASSERT_EQ(s.Check(), "");
    beams.insert(s.numBeams());
    const auto [lo, hi] = std::minmax_element(s.elevation_deg.begin(), s.elevation_deg.end());
    min_top = std::min(min_top, *hi), max_top = std::max(max_top, *hi);
    min_bottom = std::min(min_bottom, *lo), max_bottom = std::max(max_bottom, *lo);
    min_h = std::min(min_h, s.mount_height_m), max_h = std::max(max_h, s.mount_height_m);
    EXPECT_LE(std::abs(s.mount_pitch_deg), 3.0);
    EXPECT_LE(std::abs(s.mount_roll_deg), 2.0);
    EXPECT_GE(s.azimuth_step_deg, 0.08);
    EXPECT_LE(s.azimuth_step_deg, 0.4);
    // Non-uniform: the smallest and largest gap between neighbouring beams differ by 2x.
    std::vector<double> e = s.elevation_deg;
    std::sort(e.begin(), e.end());
    double gmin = 1e9, gmax = 0;
    for (std::size_t k = 1; k < e.size(); ++k)
      gmin = std::min(gmin, e[k] - e[k - 1]), gmax = std::max(gmax, e[k] - e[k - 1]);
    non_uniform = non_uniform || gmax > 2 * gmin;
  }
  EXPECT_EQ(beams, (std::set<int>{16, 32, 40, 64, 128}));
  EXPECT_GE(min_top, -1.0);
  EXPECT_LE(max_top, 22.0);
  EXPECT_LT(min_top, 2.0);
  EXPECT_GT(max_top, 18.0);
  EXPECT_GE(min_bottom, -30.0);
  EXPECT_LE(max_bottom, -10.0 + 1e-9);
  EXPECT_GE(min_h, 1.4);
  EXPECT_LE(max_h, 2.5);
  EXPECT_LT(min_h, 1.5);
  EXPECT_GT(max_h, 2.4);
  EXPECT_TRUE(non_uniform);
  std::mt19937_64 a(3), b(3);
  EXPECT_EQ(randomSensor(a), randomSensor(b));
}

TEST(Sensor, DropBeamsRemovesWholeRingsAndKeepsOne) {
  std::mt19937_64 rng(2);
  SensorModel s = builtinSensor("hdl64e");
  dropBeams(s, 0.5, rng);
  EXPECT_GT(s.numBeams(), 16);
  EXPECT_LT(s.numBeams(), 48);
  const SensorModel full = builtinSensor("hdl64e");
  for (const double e : s.elevation_deg)  // the kept beams are the sensor's own
    EXPECT_NE(std::find(full.elevation_deg.begin(), full.elevation_deg.end(), e),
              full.elevation_deg.end());
  SensorModel one = builtinSensor("vlp16");
  dropBeams(one, 0.999999, rng);
  EXPECT_EQ(one.numBeams(), 1);
}

}  // namespace
}  // namespace hmr

#include "hmr/sim/lidar.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "hmr/body/model_npz.h"
#include "hmr/sim/world.h"

namespace hmr {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

// Distance from p to triangle abc (Ericson, Real-Time Collision Detection 5.1.5).
double pointTriangleDistance(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                             const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return (p - a).norm();
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return (p - b).norm();
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return (p - (a + d1 / (d1 - d3) * ab)).norm();
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return (p - c).norm();
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return (p - (a + d2 / (d2 - d6) * ac)).norm();
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0)
    return (p - (b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b))).norm();
  const double denom = 1.0 / (va + vb + vc);
  return (p - (a + ab * vb * denom + ac * vc * denom)).norm();
}

TEST(Lidar, NoiseFreeHitsLieOnTheBodySurface) {
  const BodyModel model = loadBodyModel(HMR_TEST_MODEL);
  const SensorModel sensor = builtinSensor("hdl64e");
  const BodyParams world = placeBody(model, BodyParams{}, 2.0, Eigen::Vector2d(8, 3), Ground{});
  const BodyOutput body = model.forward(world);
  RayScene scene;
  const int person = scene.add(body.vertices, model.data().faces);
  scene.commit();
  ScanOptions o;
  o.noise = false;
  o.azimuth_min_deg = 0;
  o.azimuth_max_deg = 45;
  const Eigen::Isometry3d world_from_sensor = sensor.worldFromSensor();
  const LidarScan scan = scanScene(scene, sensor, world_from_sensor, 1, o);
  ASSERT_GT(scan.size(), 200u);
  const Faces3& f = model.data().faces;
  double worst = 0;
  for (std::size_t i = 0; i < scan.size(); i += 3) {
    EXPECT_EQ(scan.object[i], person);
    const Eigen::Vector3d p = world_from_sensor * scan.cloud.points[i].cast<double>();
    double best = 1e9;
    for (Eigen::Index t = 0; t < f.rows(); ++t) {
      best = std::min(
          best, pointTriangleDistance(p, body.vertices.row(f(t, 0)), body.vertices.row(f(t, 1)),
                                      body.vertices.row(f(t, 2))));
    }
    worst = std::max(worst, best);
  }
  EXPECT_LT(worst, 1e-3);
}

// Returns on a flat 0.5 m x 1.8 m board facing the sensor at distance d, and the count the beam
// geometry predicts: beams whose ray meets the board's height times azimuth steps across it.
std::pair<int, int> boardCounts(const SensorModel& sensor, double d) {
  RayScene scene;
  const TriangleSoup board = boxMesh(Eigen::Vector3d(d + 0.05, 0, 0), {0.1, 0.5, 1.8}, 0);
  scene.add(board.vertices, board.faces);
  scene.commit();
  ScanOptions o;
  o.noise = false;
  o.azimuth_min_deg = -10;
  o.azimuth_max_deg = 10;
  const int measured =
      static_cast<int>(scanScene(scene, sensor, sensor.worldFromSensor(), 1, o).size());
  int beams = 0;
  for (const double e : sensor.elevation_deg) {
    const double z = sensor.mount_height_m + d * std::tan(e * kDeg);
    beams += (z >= 0 && z <= 1.8) ? 1 : 0;
  }
  const double half = std::atan(0.25 / d) / kDeg;
  const int steps = static_cast<int>(std::floor(half / sensor.azimuth_step_deg)) * 2 + 1;
  return {measured, beams * steps};
}

TEST(Lidar, PointsFallWithDistanceAsTheBeamGeometryPredicts) {
  const SensorModel sensor = builtinSensor("hdl64e");
  std::vector<int> measured;
  for (const double d : {5.0, 10.0, 20.0, 40.0}) {
    const auto [m, predicted] = boardCounts(sensor, d);
    EXPECT_NEAR(m, predicted, 0.12 * predicted + 4) << "at " << d << " m";
    measured.push_back(m);
  }
  // Roughly 1/d^2: both the beams and the azimuth steps on the target scale with 1/d.
  EXPECT_GT(measured[1] * 1.0 / measured[2], 2.5);
  EXPECT_LT(measured[1] * 1.0 / measured[2], 6.0);
}

TEST(Lidar, DeterministicWhateverTheThreadCount) {
  const SensorModel sensor = builtinSensor("vlp16");
  std::mt19937_64 rng(4);
  const Ground ground(rng, 0.02, 0.05, 0.02);
  RayScene scene;
  const TriangleSoup g = ground.mesh(Eigen::Vector2d::Zero(), 30, 2, 9);
  scene.add(g.vertices, g.faces);
  const TriangleSoup car = boxMesh(Eigen::Vector3d(7, 2, 0), {4.5, 1.8, 1.5}, 0.3);
  scene.add(car.vertices, car.faces);
  scene.commit();
  ScanOptions one, two;
  Executor pool(2);
  two.executor = &pool;
  const LidarScan a = scanScene(scene, sensor, sensor.worldFromSensor(), 42, one);
  const LidarScan b = scanScene(scene, sensor, sensor.worldFromSensor(), 42, two);
  ASSERT_EQ(a.size(), b.size());
  EXPECT_GT(a.size(), 5000u);
  for (std::size_t i = 0; i < a.size(); ++i) ASSERT_EQ(a.cloud.points[i], b.cloud.points[i]);
  const LidarScan c = scanScene(scene, sensor, sensor.worldFromSensor(), 43, one);
  EXPECT_NE(a.cloud.points.size() == c.cloud.points.size() && a.cloud.points == c.cloud.points, true);
}

TEST(Lidar, DynamicObjectsMoveAndCanBeHidden) {
  const SensorModel sensor = builtinSensor("vlp16");
  RayScene scene;
  TriangleSoup box = boxMesh(Eigen::Vector3d(5, 0, 0), {0.5, 0.5, 2}, 0);
  const int id = scene.add(box.vertices, box.faces, true);
  scene.commit();
  ScanOptions o;
  o.noise = false;
  EXPECT_GT(scanScene(scene, sensor, sensor.worldFromSensor(), 1, o).size(), 20u);
  box.vertices.col(0).array() += 100;  // out of range
  scene.update(id, box.vertices);
  scene.commit();
  EXPECT_EQ(scanScene(scene, sensor, sensor.worldFromSensor(), 1, o).size(), 0u);
  box.vertices.col(0).array() -= 100;
  scene.update(id, box.vertices);
  scene.setEnabled(id, false);
  scene.commit();
  EXPECT_EQ(scanScene(scene, sensor, sensor.worldFromSensor(), 1, o).size(), 0u);
}

}  // namespace
}  // namespace hmr

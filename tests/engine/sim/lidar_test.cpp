#include "hmr/sim/lidar.h"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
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
  EXPECT_NE(a.cloud.points.size() == c.cloud.points.size() && a.cloud.points == c.cloud.points,
            true);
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

// Statistical tests of range noise and dropout against the documented model, on flat ground
// (z = 0) seen by an untilted HDL-64E: a beam at elevation e < 0 meets the ground at range
// r = h / sin(-e) with cos(incidence) = sin(-e), so its dropout probability follows from the
// formula alone, p = dropout + dropout_far (r/max)^2 + dropout_grazing (1 - cos i)^2, with no
// use of what the ray caster reports. Every check allows 4.5 standard errors: for a seed drawn
// at random, each fails falsely with probability ~7e-6, all of them together < 2e-4 (a fixed
// seed makes each run the same: the scan draws from a hash of the seed and the ray).
struct FlatGround {
  RayScene scene;
  FlatGround() {
    Points3 v(4, 3);
    v << -300, -300, 0, 300, -300, 0, 300, 300, 0, -300, 300, 0;
    Faces3 f(2, 3);
    f << 0, 1, 2, 0, 2, 3;
    scene.add(v, f);
    scene.commit();
  }
};

SensorModel quietHdl64e() {
  SensorModel s = builtinSensor("hdl64e");
  s.range_noise_m = 0;
  s.dropout = s.dropout_far = s.dropout_grazing = 0;
  return s;
}

LidarScan scanGround(const FlatGround& g, const SensorModel& s, const Eigen::Isometry3d& pose,
                     bool noise, std::uint64_t seed = 7) {
  ScanOptions o;
  o.noise = noise;
  o.azimuth_min_deg = -30;
  o.azimuth_max_deg = 30;
  return scanScene(g.scene, s, pose, seed, o);
}

Eigen::Isometry3d untilted(const SensorModel& s) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.translation().z() = s.mount_height_m;
  return t;
}

TEST(Lidar, RangeNoiseIsGaussianWithTheStatedSigma) {
  const FlatGround g;
  SensorModel s = quietHdl64e();
  s.range_noise_m = 0.05;
  const double h = s.mount_height_m, sigma = s.range_noise_m;
  const LidarScan clean = scanGround(g, s, untilted(s), false);
  const LidarScan scan = scanGround(g, s, untilted(s), true);
  ASSERT_EQ(scan.size(), clean.size()) << "no dropout configured, yet returns went missing";
  ASSERT_GT(scan.size(), 30000u);
  // Error of each return: measured range minus the true range along its direction.
  double sum = 0, sum2 = 0;
  int within1 = 0, within2 = 0;
  for (const Eigen::Vector3f& pf : scan.cloud.points) {
    const Eigen::Vector3d p = pf.cast<double>();
    const double e = p.norm() - h / (-p.z() / p.norm());
    sum += e;
    sum2 += e * e;
    within1 += std::abs(e) < sigma ? 1 : 0;
    within2 += std::abs(e) < 2 * sigma ? 1 : 0;
  }
  const double n = static_cast<double>(scan.size());
  const double mean = sum / n, sd = std::sqrt(sum2 / n - mean * mean);
  EXPECT_NEAR(mean, 0, 4.5 * sigma / std::sqrt(n));        // unbiased
  EXPECT_NEAR(sd, sigma, 4.5 * sigma / std::sqrt(2 * n));  // the stated sigma
  const double p1 = 0.682689, p2 = 0.954500;               // Gaussian shares
  EXPECT_NEAR(within1 / n, p1, 4.5 * std::sqrt(p1 * (1 - p1) / n));
  EXPECT_NEAR(within2 / n, p2, 4.5 * std::sqrt(p2 * (1 - p2) / n));
}

// Returns per range band against the formula, one term at a time.
void expectDropoutFollowsTheFormula(const SensorModel& s, const std::string& what) {
  SCOPED_TRACE(what);
  const FlatGround g;
  const LidarScan clean = scanGround(g, s, untilted(s), false);
  const LidarScan scan = scanGround(g, s, untilted(s), true);
  std::vector<int> rays(s.elevation_deg.size(), 0), kept(s.elevation_deg.size(), 0);
  for (const int b : clean.beam) ++rays[static_cast<std::size_t>(b)];
  for (const int b : scan.beam) ++kept[static_cast<std::size_t>(b)];
  const double bands[] = {0, 6, 12, 30, 120};
  for (int k = 0; k < 4; ++k) {
    double expected = 0, variance = 0;
    int observed = 0, n = 0;
    for (std::size_t b = 0; b < rays.size(); ++b) {
      if (rays[b] == 0) continue;
      const double down = std::sin(-s.elevation_deg[b] * kDeg);
      ASSERT_GT(down, 0) << "beam " << b << " above the horizon hit the ground";
      const double r = s.mount_height_m / down, rel = r / s.max_range_m, graze = 1 - down;
      if (r < bands[k] || r >= bands[k + 1]) continue;
      const double p = s.dropout + s.dropout_far * rel * rel + s.dropout_grazing * graze * graze;
      expected += rays[b] * (1 - p);
      variance += rays[b] * p * (1 - p);
      observed += kept[b];
      n += rays[b];
    }
    ASSERT_GT(n, 3000) << "band " << bands[k] << "-" << bands[k + 1] << " m";
    EXPECT_NEAR(observed, expected, 4.5 * std::sqrt(variance) + 1)
        << "band " << bands[k] << "-" << bands[k + 1] << " m: " << n << " rays";
  }
}

TEST(Lidar, DropoutFollowsTheDocumentedFormula) {
  SensorModel s = quietHdl64e();
  s.dropout = 0.1;
  expectDropoutFollowsTheFormula(s, "dropout 0.1");
  s = quietHdl64e();
  s.dropout_far = 0.8;  // p from 0.001 at 4 m to 0.55 at 99 m
  expectDropoutFollowsTheFormula(s, "dropout_far 0.8");
  s = quietHdl64e();
  s.dropout_grazing = 0.9;  // p from 0.29 at 4 m to 0.87 at 99 m
  expectDropoutFollowsTheFormula(s, "dropout_grazing 0.9");
  s = builtinSensor("hdl64e");  // the defaults, all terms at once
  expectDropoutFollowsTheFormula(s, "hdl64e defaults");
}

// Mount pitch and roll: the ground seen from a tilted sensor. Pitch > 0 turns the forward
// axis (x) down, roll > 0 lifts the left side (y): world up, in the sensor frame, is
// (-sin pitch cos roll, sin roll, cos pitch cos roll), and the ground stays mount_height_m
// from the sensor.
TEST(Lidar, MountPitchAndRollTiltTheGroundAsStated) {
  const FlatGround g;
  for (const auto& [pitch, roll] : {std::pair{4.0, 0.0}, {0.0, -3.0}, {5.0, 2.5}}) {
    SCOPED_TRACE("pitch " + std::to_string(pitch) + ", roll " + std::to_string(roll));
    SensorModel s = quietHdl64e();
    s.mount_pitch_deg = pitch;
    s.mount_roll_deg = roll;
    ScanOptions o;
    o.noise = false;
    const LidarScan scan = scanScene(g.scene, s, s.worldFromSensor(), 1, o);
    ASSERT_GT(scan.size(), 100000u);
    // Least-squares plane through the returns (sensor frame).
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (const auto& p : scan.cloud.points) c += p.cast<double>();
    c /= static_cast<double>(scan.size());
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    for (const auto& p : scan.cloud.points) {
      const Eigen::Vector3d q = p.cast<double>() - c;
      cov += q * q.transpose();
    }
    Eigen::Vector3d n = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(cov).eigenvectors().col(0);
    if (n.z() < 0) n = -n;
    const double th = pitch * kDeg, ro = roll * kDeg;
    const Eigen::Vector3d up(-std::sin(th) * std::cos(ro), std::sin(ro),
                             std::cos(th) * std::cos(ro));
    EXPECT_LT(std::acos(std::min(1.0, n.dot(up))), 1e-4) << "normal " << n.transpose();
    EXPECT_NEAR(-n.dot(c), s.mount_height_m, 1e-3);
  }
}

}  // namespace
}  // namespace hmr

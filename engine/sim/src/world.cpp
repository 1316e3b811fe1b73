#include "hmr/sim/world.h"

#include <cmath>
#include <numbers>

#include "hmr/core/random.h"
#include "hmr/sim/lidar.h"

namespace hmr {
namespace {}  // namespace

TriangleSoup boxMesh(const Eigen::Vector3d& base, const Eigen::Vector3d& size, double yaw) {
  TriangleSoup b;
  b.vertices.resize(8, 3);
  const Eigen::Matrix3d r = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  for (int i = 0; i < 8; ++i) {
    const Eigen::Vector3d local((i & 1 ? 0.5 : -0.5) * size.x(), (i & 2 ? 0.5 : -0.5) * size.y(),
                                (i & 4 ? 1.0 : 0.0) * size.z());
    b.vertices.row(i) = (base + r * local).transpose();
  }
  b.faces.resize(12, 3);
  b.faces << 0, 2, 1, 1, 2, 3, 4, 5, 6, 5, 7, 6, 0, 1, 4, 1, 5, 4, 2, 6, 3, 3, 6, 7, 0, 4, 2, 2, 4,
      6, 1, 3, 5, 3, 7, 5;
  return b;
}

Ground::Ground(std::mt19937_64& rng, double max_grade, double bump_m, double noise_m)
    : noise_m_(noise_m) {
  const double dir = uniformIn(rng, 0, 2 * std::numbers::pi), grade = uniformIn(rng, 0, max_grade);
  slope_ = grade * Eigen::Vector2d(std::cos(dir), std::sin(dir));
  for (auto& b : bumps_) {
    const double wavelength = uniformIn(rng, 8, 40),
                 angle = uniformIn(rng, 0, 2 * std::numbers::pi);
    b << 2 * std::numbers::pi / wavelength * std::cos(angle),
        2 * std::numbers::pi / wavelength * std::sin(angle),
        uniformIn(rng, 0, 2 * std::numbers::pi), uniformIn(rng, 0, bump_m);
  }
}

double Ground::height(double x, double y) const {
  double z = slope_.x() * x + slope_.y() * y;
  for (const auto& b : bumps_) z += b[3] * std::sin(b[0] * x + b[1] * y + b[2]);
  return z;
}

TriangleSoup Ground::mesh(const Eigen::Vector2d& centre, double radius, double cell,
                          std::uint64_t seed) const {
  const int n = std::max(1, static_cast<int>(std::ceil(2 * radius / cell)));
  TriangleSoup g;
  g.vertices.resize((n + 1) * (n + 1), 3);
  for (int i = 0; i <= n; ++i) {
    for (int j = 0; j <= n; ++j) {
      const double x = centre.x() - radius + 2 * radius * i / n,
                   y = centre.y() - radius + 2 * radius * j / n;
      const double u = unitFromBits(mixSeed(seed, static_cast<std::uint64_t>(i * (n + 1) + j)));
      g.vertices.row(i * (n + 1) + j) << x, y, height(x, y) + noise_m_ * (2 * u - 1);
    }
  }
  g.faces.resize(2 * n * n, 3);
  int f = 0;
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      const int a = i * (n + 1) + j, b = a + 1, c = a + n + 1, d = c + 1;
      g.faces.row(f++) << a, c, b;
      g.faces.row(f++) << b, c, d;
    }
  }
  return g;
}

std::optional<TriangleSoup> chairFor(const BodyOutput& body, double heading, const Ground& ground) {
  const double floor = ground.height(body.joints(0, 0), body.joints(0, 1));
  const double seat = body.joints(0, 2) - 0.1 - floor;
  if (seat < 0.15) return std::nullopt;
  return boxMesh(Eigen::Vector3d(body.joints(0, 0), body.joints(0, 1), floor - 0.05),
                 {0.45, 0.45, seat + 0.05}, heading);
}

BodyParams placeBody(const BodyModel& model, const BodyParams& model_params, double heading,
                     const Eigen::Vector2d& xy, const Ground& ground) {
  const Eigen::Matrix3d r = worldFromModelRotation(heading);
  BodyParams centred = model_params;
  centred.transl.setZero();
  BodyParams p = model.transformParams(centred, r, Eigen::Vector3d::Zero());
  const BodyOutput out = model.forward(p);
  const Eigen::Vector3d pelvis = out.joints.row(0).transpose();
  Eigen::Vector3d shift(xy.x() - pelvis.x(), xy.y() - pelvis.y(), 0);
  shift.z() = ground.height(xy.x(), xy.y()) - out.vertices.col(2).minCoeff();
  p.transl += shift;
  return p;
}

}  // namespace hmr

// Street furniture and vegetation built from boxes, cylinders and lumpy ellipsoids.
#include <Eigen/Geometry>
#include <cmath>
#include <numbers>

#include "hmr/core/random.h"
#include "hmr/sim/world.h"

namespace hmr {
namespace {

constexpr double kPi = std::numbers::pi;

// An object's own frame: u along its yaw, v across, z up from the ground under its centre.
struct Frame2 {
  Eigen::Vector2d at;
  Eigen::Vector2d u, v;
  double z0;
  Eigen::Vector3d operator()(double pu, double pv, double pz) const {
    const Eigen::Vector2d xy = at + pu * u + pv * v;
    return {xy.x(), xy.y(), z0 + pz};
  }
};

// A box of `size` whose bottom face is centred at local (pu, pv, pz).
TriangleSoup localBox(const Frame2& f, double yaw, double pu, double pv, double pz,
                      const Eigen::Vector3d& size) {
  return boxMesh(f(pu, pv, pz), size, yaw);
}

void tree(TriangleSoup& m, const Frame2& f, std::mt19937_64& rng) {
  const double trunk_r = uniformIn(rng, 0.1, 0.3), crown_bottom = uniformIn(rng, 1.5, 4.0);
  const double rh = uniformIn(rng, 1.0, 2.5), rz = uniformIn(rng, 1.0, 2.5);
  appendMesh(m, cylinderMesh(f(0, 0, -0.1), f(0, 0, crown_bottom + rz), trunk_r));
  appendMesh(m, ellipsoidMesh(f(0, 0, crown_bottom + rz), {rh, rh * uniformIn(rng, 0.8, 1.0), rz},
                              0, 0.15, rng));
}

void bush(TriangleSoup& m, const Frame2& f, double yaw, std::mt19937_64& rng, double length) {
  const Eigen::Vector3d radii(length / 2, uniformIn(rng, 0.35, 0.6), uniformIn(rng, 0.35, 0.8));
  appendMesh(m, ellipsoidMesh(f(0, 0, 0.85 * radii.z()), radii, yaw, 0.15, rng));
}

void signPost(TriangleSoup& m, const Frame2& f, double yaw, std::mt19937_64& rng) {
  const double h = uniformIn(rng, 2.0, 3.0), board = uniformIn(rng, 0.4, 0.8);
  appendMesh(m, cylinderMesh(f(0, 0, -0.1), f(0, 0, h), uniformIn(rng, 0.03, 0.05), 8));
  appendMesh(m, localBox(f, yaw, 0, 0.06, h - board, {board, 0.04, board}));
}

void lampPost(TriangleSoup& m, const Frame2& f, double yaw, std::mt19937_64& rng) {
  const double h = uniformIn(rng, 4.0, 8.0), arm = uniformIn(rng, 0.8, 1.6);
  appendMesh(m, cylinderMesh(f(0, 0, -0.1), f(0, 0, h), uniformIn(rng, 0.07, 0.12)));
  appendMesh(m, cylinderMesh(f(0, 0, h - 0.1), f(arm, 0, h - 0.1), 0.05, 8));
  appendMesh(m, localBox(f, yaw, arm, 0, h - 0.35, {0.5, 0.25, 0.2}));
}

void bicycle(TriangleSoup& m, const Frame2& f, std::mt19937_64& rng) {
  const double r = uniformIn(rng, 0.3, 0.36), hub = 0.53, tube = 0.02;
  for (const double cu : {-hub, hub}) {  // wheels: rings of tyre segments
    constexpr int kSegments = 14;
    for (int k = 0; k < kSegments; ++k) {
      const double a0 = 2 * kPi * k / kSegments, a1 = 2 * kPi * (k + 1) / kSegments;
      appendMesh(m, cylinderMesh(f(cu + r * std::cos(a0), 0, r + r * std::sin(a0)),
                                 f(cu + r * std::cos(a1), 0, r + r * std::sin(a1)), 0.025, 6));
    }
  }
  const Eigen::Vector3d rear = f(-hub, 0, r), front = f(hub, 0, r), bracket = f(-0.08, 0, 0.3),
                        seat = f(-0.22, 0, 0.85), head = f(0.36, 0, 0.9);
  for (const auto& [a, b] : {std::pair{rear, seat},
                             {seat, bracket},
                             {bracket, head},
                             {head, front},
                             {seat, head},
                             {rear, bracket}})
    appendMesh(m, cylinderMesh(a, b, tube, 6));
  appendMesh(m, cylinderMesh(f(-0.24, 0, 0.85), f(-0.24, 0, 0.95), tube, 6));
  appendMesh(m, cylinderMesh(f(-0.36, 0, 0.97), f(-0.1, 0, 0.97), 0.05, 6));  // saddle
  appendMesh(m, cylinderMesh(head, f(0.38, 0, 1.05), tube, 6));
  appendMesh(m, cylinderMesh(f(0.38, -0.28, 1.05), f(0.38, 0.28, 1.05), tube, 6));  // handlebar
}

void bench(TriangleSoup& m, const Frame2& f, double yaw, std::mt19937_64& rng) {
  const double len = uniformIn(rng, 1.4, 2.0);
  appendMesh(m, localBox(f, yaw, 0, 0, 0.42, {len, 0.45, 0.06}));
  appendMesh(m, localBox(f, yaw, 0, -0.2, 0.55, {len, 0.05, 0.35}));
  for (const double su : {-1.0, 1.0}) {
    for (const double sv : {-1.0, 1.0})
      appendMesh(m, localBox(f, yaw, su * (len / 2 - 0.1), sv * 0.17, -0.05, {0.06, 0.06, 0.5}));
  }
}

void fence(TriangleSoup& m, const Frame2& f, double yaw, std::mt19937_64& rng) {
  const double len = uniformIn(rng, 4, 12), h = uniformIn(rng, 1.0, 1.8);
  const int posts = static_cast<int>(len / 2) + 1;
  for (int k = 0; k < posts; ++k) {
    const double pu = -len / 2 + len * k / (posts - 1);
    appendMesh(m, localBox(f, yaw, pu, 0, -0.1, {0.08, 0.08, h + 0.1}));
  }
  const int rails = 2 + static_cast<int>(rng() % 2);
  for (int k = 0; k < rails; ++k)
    appendMesh(m, localBox(f, yaw, 0, 0, 0.2 + (h - 0.3) * k / (rails - 1), {len, 0.04, 0.08}));
}

// A wall of floors x columns; each column has a window (no return through glass), the ground
// floor one door.
void facade(TriangleSoup& m, const Frame2& f, double yaw, std::mt19937_64& rng) {
  const double col = 2.5, floor_h = 3.0, thick = 0.3;
  const int cols = 4 + static_cast<int>(rng() % 9), floors = 1 + static_cast<int>(rng() % 3);
  const int door = static_cast<int>(rng() % static_cast<std::uint64_t>(cols));
  for (int fl = 0; fl < floors; ++fl) {
    for (int c = 0; c < cols; ++c) {
      const double pu = (c - 0.5 * (cols - 1)) * col, z = fl * floor_h - (fl == 0 ? 0.1 : 0);
      const bool is_door = fl == 0 && c == door;
      const double gap = is_door ? 1.0 : 1.2, sill = is_door ? 0.0 : 0.9, top = is_door ? 2.2 : 2.3;
      if (sill > 0) appendMesh(m, localBox(f, yaw, pu, 0, z, {col, thick, sill}));
      appendMesh(m, localBox(f, yaw, pu, 0, z + top, {col, thick, floor_h - top}));
      for (const double s : {-1.0, 1.0})
        appendMesh(m, localBox(f, yaw, pu + s * (gap + col) / 4, 0, z + sill,
                               {(col - gap) / 2, thick, top - sill}));
      if (!is_door)  // a protruding sill
        appendMesh(
            m, localBox(f, yaw, pu, thick / 2 + 0.06, z + sill - 0.08, {gap + 0.2, 0.12, 0.08}));
    }
  }
}

void car(TriangleSoup& m, const Frame2& f, double yaw, std::mt19937_64& rng) {
  const double len = uniformIn(rng, 3.9, 4.9), wid = uniformIn(rng, 1.7, 1.9),
               body = uniformIn(rng, 0.6, 0.8), cabin = uniformIn(rng, 0.45, 0.65);
  const double clearance = 0.28, wheel_r = 0.32;
  appendMesh(m, localBox(f, yaw, 0, 0, clearance, {len, wid, body}));
  appendMesh(m, localBox(f, yaw, -0.08 * len, 0, clearance + body,
                         {uniformIn(rng, 0.45, 0.6) * len, 0.9 * wid, cabin}));
  for (const double su : {-1.0, 1.0}) {
    for (const double sv : {-1.0, 1.0})
      appendMesh(m, cylinderMesh(f(su * 0.33 * len, sv * (wid / 2 - 0.2), wheel_r),
                                 f(su * 0.33 * len, sv * (wid / 2 + 0.01), wheel_r), wheel_r, 12));
  }
}

}  // namespace

TriangleSoup cylinderMesh(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double radius,
                          int segments) {
  const Eigen::Vector3d axis = (b - a).normalized();
  const Eigen::Vector3d e1 = axis.unitOrthogonal(), e2 = axis.cross(e1);
  TriangleSoup m;
  m.vertices.resize(2 * segments + 2, 3);
  m.faces.resize(4 * segments, 3);
  for (int k = 0; k < segments; ++k) {
    const double t = 2 * kPi * k / segments;
    const Eigen::Vector3d d = radius * (std::cos(t) * e1 + std::sin(t) * e2);
    m.vertices.row(k) = (a + d).transpose();
    m.vertices.row(segments + k) = (b + d).transpose();
  }
  m.vertices.row(2 * segments) = a.transpose();
  m.vertices.row(2 * segments + 1) = b.transpose();
  for (int k = 0; k < segments; ++k) {
    const int n = (k + 1) % segments;
    m.faces.row(4 * k) << k, n, segments + k;
    m.faces.row(4 * k + 1) << n, segments + n, segments + k;
    m.faces.row(4 * k + 2) << 2 * segments, n, k;
    m.faces.row(4 * k + 3) << 2 * segments + 1, segments + k, segments + n;
  }
  return m;
}

TriangleSoup ellipsoidMesh(const Eigen::Vector3d& centre, const Eigen::Vector3d& radii, double yaw,
                           double lumps, std::mt19937_64& rng) {
  constexpr int kRings = 9, kSegments = 18;
  const Eigen::Matrix3d r = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  TriangleSoup m;
  m.vertices.resize((kRings - 1) * kSegments + 2, 3);
  auto lump = [&] { return 1 + uniformIn(rng, -lumps, lumps); };
  for (int i = 1; i < kRings; ++i) {
    const double polar = kPi * i / kRings;
    for (int k = 0; k < kSegments; ++k) {
      const double az = 2 * kPi * k / kSegments;
      const Eigen::Vector3d unit(std::sin(polar) * std::cos(az), std::sin(polar) * std::sin(az),
                                 std::cos(polar));
      m.vertices.row((i - 1) * kSegments + k) =
          (centre + r * (lump() * unit.cwiseProduct(radii))).transpose();
    }
  }
  const int top = (kRings - 1) * kSegments, bottom = top + 1;
  m.vertices.row(top) = (centre + Eigen::Vector3d(0, 0, radii.z() * lump())).transpose();
  m.vertices.row(bottom) = (centre - Eigen::Vector3d(0, 0, radii.z() * lump())).transpose();
  std::vector<Eigen::Vector3i> faces;
  for (int k = 0; k < kSegments; ++k) {
    const int n = (k + 1) % kSegments;
    faces.emplace_back(top, k, n);
    faces.emplace_back(bottom, (kRings - 2) * kSegments + n, (kRings - 2) * kSegments + k);
    for (int i = 0; i + 1 < kRings - 1; ++i) {
      const int a = i * kSegments + k, b = i * kSegments + n;
      faces.emplace_back(a, a + kSegments, b);
      faces.emplace_back(b, a + kSegments, b + kSegments);
    }
  }
  m.faces.resize(static_cast<Eigen::Index>(faces.size()), 3);
  for (std::size_t i = 0; i < faces.size(); ++i)
    m.faces.row(static_cast<Eigen::Index>(i)) = faces[i].transpose();
  return m;
}

void appendMesh(TriangleSoup& to, const TriangleSoup& part) {
  const Eigen::Index v0 = to.vertices.rows(), f0 = to.faces.rows();
  to.vertices.conservativeResize(v0 + part.vertices.rows(), 3);
  to.vertices.bottomRows(part.vertices.rows()) = part.vertices;
  to.faces.conservativeResize(f0 + part.faces.rows(), 3);
  to.faces.bottomRows(part.faces.rows()) = part.faces.array() + static_cast<int>(v0);
}

TriangleSoup streetObject(StreetObject kind, const Eigen::Vector2d& at, double yaw,
                          const Ground& ground, std::mt19937_64& rng) {
  const Frame2 f{at, Eigen::Vector2d(std::cos(yaw), std::sin(yaw)),
                 Eigen::Vector2d(-std::sin(yaw), std::cos(yaw)), ground.height(at.x(), at.y())};
  TriangleSoup m;
  switch (kind) {
    case StreetObject::kTree:
      tree(m, f, rng);
      break;
    case StreetObject::kBush:
      bush(m, f, yaw, rng, uniformIn(rng, 0.8, 2.4));
      break;
    case StreetObject::kHedge:
      bush(m, f, yaw, rng, uniformIn(rng, 3, 8));
      break;
    case StreetObject::kSignPost:
      signPost(m, f, yaw, rng);
      break;
    case StreetObject::kLampPost:
      lampPost(m, f, yaw, rng);
      break;
    case StreetObject::kBicycle:
      bicycle(m, f, rng);
      break;
    case StreetObject::kBench:
      bench(m, f, yaw, rng);
      break;
    case StreetObject::kBollard: {
      const double h = uniformIn(rng, 0.8, 1.1);
      m = cylinderMesh(f(0, 0, -0.1), f(0, 0, h), uniformIn(rng, 0.08, 0.13));
      break;
    }
    case StreetObject::kFence:
      fence(m, f, yaw, rng);
      break;
    case StreetObject::kFacade:
      facade(m, f, yaw, rng);
      break;
    case StreetObject::kCar:
      car(m, f, yaw, rng);
      break;
  }
  return m;
}

StreetFootprint streetObjectFootprint(StreetObject kind) {
  switch (kind) {
    case StreetObject::kTree:
      return {0, 2.6};
    case StreetObject::kBush:
      return {1.2, 0.7};
    case StreetObject::kHedge:
      return {4.0, 0.7};
    case StreetObject::kSignPost:
      return {0, 0.5};
    case StreetObject::kLampPost:
      return {0.8, 0.5};
    case StreetObject::kBicycle:
      return {0.9, 0.35};
    case StreetObject::kBench:
      return {1.0, 0.35};
    case StreetObject::kBollard:
      return {0, 0.15};
    case StreetObject::kFence:
      return {6.0, 0.1};
    case StreetObject::kFacade:
      return {15.0, 0.5};
    case StreetObject::kCar:
      return {2.5, 1.0};
  }
  return {0, 1};
}

}  // namespace hmr

#pragma once
// Building blocks of synthetic worlds (world frame: z up, metres, ground near z = 0).
#include <Eigen/Geometry>
#include <cstdint>
#include <optional>
#include <random>

#include "hmr/body/body_model.h"
#include "hmr/body/rotation.h"
#include "hmr/core/types.h"

namespace hmr {

struct TriangleSoup {
  Points3 vertices;
  Faces3 faces;
};

// An axis-aligned box (in its own frame) of `size`, rotated by `yaw` about z, its bottom face
// centred at `base`.
TriangleSoup boxMesh(const Eigen::Vector3d& base, const Eigen::Vector3d& size, double yaw);

// A capped cylinder of `radius` from `a` to `b` (`segments` around).
TriangleSoup cylinderMesh(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double radius,
                          int segments = 10);
// An ellipsoid of `radii` (in its own frame, turned by `yaw` about z) around `centre`; `lumps`
// scales each vertex's radius by a random factor in [1 - lumps, 1 + lumps] (foliage).
TriangleSoup ellipsoidMesh(const Eigen::Vector3d& centre, const Eigen::Vector3d& radii, double yaw,
                           double lumps, std::mt19937_64& rng);
// `part` appended to `to` (faces renumbered).
void appendMesh(TriangleSoup& to, const TriangleSoup& part);

// A gently sloped, bumpy ground: z = slope . (x, y) + sum of a few low sinusoids + noise.
class Ground {
 public:
  Ground(std::mt19937_64& rng, double max_grade, double bump_m, double noise_m);
  Ground() = default;  // flat
  double height(double x, double y) const;
  // A square grid mesh of half-width `radius` around `centre` (x, y), cells of `cell` metres.
  TriangleSoup mesh(const Eigen::Vector2d& centre, double radius, double cell,
                    std::uint64_t seed) const;

 private:
  Eigen::Vector2d slope_ = Eigen::Vector2d::Zero();
  // (kx, ky, phase, amplitude); Eigen types are not zeroed by {}, so spell the zeros out.
  std::array<Eigen::Vector4d, 3> bumps_ = {Eigen::Vector4d::Zero(), Eigen::Vector4d::Zero(),
                                           Eigen::Vector4d::Zero()};
  double noise_m_ = 0;
};

// A chair for a seated body (world frame): a box from the ground to just under the pelvis,
// turned with the body; none when the pelvis is too low for one.
std::optional<TriangleSoup> chairFor(const BodyOutput& body, double heading, const Ground& ground);

// Places a body in the world: heading about z, the pelvis above (x, y), the lowest vertex on
// the ground. Returns parameters whose forward pass gives the world-frame mesh.
BodyParams placeBody(const BodyModel& model, const BodyParams& model_params, double heading,
                     const Eigen::Vector2d& xy, const Ground& ground);

// Street furniture and vegetation for scenes: what real streets hold beside people.
enum class StreetObject {
  kTree,      // trunk and crown (some crowns high enough to leave the trunk bare)
  kBush,      // a lumpy ellipsoid on the ground
  kHedge,     // a long lumpy row
  kSignPost,  // a thin post with a board
  kLampPost,  // a tall post with an arm
  kBicycle,   // parked: wheels, frame, saddle, handlebar
  kBench,     // seat, backrest, legs
  kBollard,   // a short post
  kFence,     // posts with rails
  kFacade,    // a wall with window sills, pillars and a door recess
  kCar,       // body, cabin and wheels
};
// The object standing at `at` (x, y) on the ground, turned by `yaw`; sizes drawn from `rng`.
TriangleSoup streetObject(StreetObject kind, const Eigen::Vector2d& at, double yaw,
                          const Ground& ground, std::mt19937_64& rng);
// The largest footprint of an object of this kind: a segment of half_length along its yaw,
// widened by radius.
struct StreetFootprint {
  double half_length = 0, radius = 0;
};
StreetFootprint streetObjectFootprint(StreetObject kind);

}  // namespace hmr

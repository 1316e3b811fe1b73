#pragma once
// A ray-casting scene of triangle meshes (Embree 3 behind a small interface).
//
// Every object is its own acceleration structure, instanced into a top-level scene: static
// objects are built once with high quality, dynamic ones (posed bodies) are refitted when their
// vertices change, so a new frame rebuilds only what moved. World frame, metres.
// Queries are thread-safe once commit() has returned.
#include <Eigen/Core>
#include <memory>
#include <vector>

#include "hmr/core/types.h"

namespace hmr {

struct RayHit {
  bool hit = false;
  float distance = 0;       // along the (unit) ray direction
  float cos_incidence = 0;  // |cos| of the angle between the ray and the surface normal
  int object = -1;          // id returned by add()
};

class RayScene {
 public:
  RayScene();
  ~RayScene();
  RayScene(const RayScene&) = delete;
  RayScene& operator=(const RayScene&) = delete;

  // Adds a mesh; returns its object id. `dynamic` meshes may later get new vertex positions.
  int add(const Points3& vertices, const Faces3& faces, bool dynamic = false);
  // New vertex positions for a dynamic object (same count as when added).
  void update(int object, const Points3& vertices);
  void setEnabled(int object, bool enabled);
  // Rebuilds what changed since the last commit; queries need a committed scene.
  void commit();

  RayHit cast(const Eigen::Vector3f& origin, const Eigen::Vector3f& direction, float t_near,
              float t_far) const;
  int numObjects() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace hmr

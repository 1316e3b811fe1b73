#pragma once
// Mirror-symmetric mesh reduction by half-edge collapse.
//
// A half-edge collapse u -> v deletes vertex u and moves its faces onto v, so the reduced mesh
// uses a subset of the input vertices at their original positions: per-vertex data (skinning
// weights, shape offsets, mirror maps) carries over exactly. Collapses are ordered by the
// quadric error (Garland-Heckbert) at v plus a small edge-length term that keeps the density
// even; a collapse is refused when it would break the link condition (so a closed genus-0 mesh
// stays one), flip a face, or create a triangle of quality below `min_quality`
// (quality = 4 sqrt(3) area / sum of squared edge lengths, 1 for an equilateral triangle).
// With a mirror map, u -> v and mirror(u) -> mirror(v) are collapsed together, so the kept set
// is closed under the mirror. Deterministic.
#include <vector>

#include "hmr/core/types.h"

namespace hmr {

struct DecimateOptions {
  int target_vertices = 6890;
  double min_quality = 0.25;
  double length_weight = 0.05;  // weight of |u - v|^2 relative to the quadric error
};

struct DecimateResult {
  std::vector<int> kept;  // indices of kept input vertices, ascending
  Faces3 faces;           // triangles over the kept vertices (indices into `kept`)
};

// `mirror` is empty or maps every vertex to its mirror image (an involution).
// Throws hmr::InputError when the mesh is not a closed manifold triangle mesh.
DecimateResult decimateMesh(const Points3& vertices, const Faces3& faces,
                            const std::vector<int>& mirror, const DecimateOptions& options);

// Triangle quality 4 sqrt(3) A / (a^2 + b^2 + c^2): 1 for equilateral, 0 for degenerate.
double triangleQuality(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                       const Eigen::Vector3d& c);

}  // namespace hmr

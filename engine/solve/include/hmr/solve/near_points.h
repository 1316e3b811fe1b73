#pragma once
// Which points lie within a radius of a body's vertices: the scene layer's explained share and
// the correction refit's point gate.
#include <Eigen/Core>
#include <vector>

#include "hmr/core/types.h"

namespace hmr {

// near[i] == 1 when points[i] lies within `radius` of some row of `vertices` (a hash grid of
// the vertices with cells of `radius`: a point's near vertices lie in the 27 cells around it).
std::vector<char> nearVertices(const std::vector<Eigen::Vector3f>& points, const Points3& vertices,
                               double radius);

}  // namespace hmr

#pragma once
// Vertex hierarchy for coarse-to-fine mesh networks (Pose2Mesh / LiDAR-HMR).
//
// Level 0 is the full mesh. Level l+1 comes from level l by heavy-edge matching on the level's
// weighted graph (edge weights count the fine edges between two clusters): vertices are visited
// in order of increasing degree (ties by index), each unmatched vertex is matched with the
// unmatched neighbour maximising w_ij (1/d_i + 1/d_j), so every coarse vertex has one or two
// children. Coarse faces are the fine faces mapped through the parents, degenerate and
// duplicate ones dropped. Deterministic.
#include <Eigen/SparseCore>
#include <vector>

#include "hmr/core/types.h"

namespace hmr {

struct HierarchyLevel {
  int num_vertices = 0;
  Faces3 faces;
  // parent[i]: the vertex of this level that vertex i of the next finer level merges into
  // (empty for level 0).
  std::vector<int> parent;
};

class MeshHierarchy {
 public:
  MeshHierarchy() = default;
  // Builds `num_levels` levels (level 0 included) from a triangle mesh.
  static MeshHierarchy build(int num_vertices, const Faces3& faces, int num_levels = 10);
  // Rebuilds the graphs of a stored hierarchy; throws hmr::InputError if it is inconsistent.
  static MeshHierarchy fromLevels(std::vector<HierarchyLevel> levels);

  int numLevels() const { return static_cast<int>(levels_.size()); }
  const HierarchyLevel& level(int l) const { return levels_.at(static_cast<std::size_t>(l)); }
  const std::vector<HierarchyLevel>& levels() const { return levels_; }

  // Row-normalised (I + A) of the level's graph, A the binary adjacency (no self loops).
  Eigen::SparseMatrix<double, Eigen::RowMajor> normalizedAdjacency(int l) const;
  // The level-0 vertex -> level-l vertex map.
  std::vector<int> mapToLevel(int l) const;
  // Positions of level l: each coarse vertex is the mean of its children, recursively
  // (input: level-0 positions).
  Points3 coarsen(const Points3& level0, int l) const;

 private:
  std::vector<HierarchyLevel> levels_;
  // Weighted symmetric graph per level (self loops hold the weight merged inside a cluster).
  std::vector<Eigen::SparseMatrix<double, Eigen::RowMajor>> graphs_;
};

}  // namespace hmr

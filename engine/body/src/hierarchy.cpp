#include "hmr/body/hierarchy.h"

#include <fmt/format.h>

#include <algorithm>
#include <numeric>
#include <set>

#include "hmr/core/error.h"

namespace hmr {
namespace {

using Graph = Eigen::SparseMatrix<double, Eigen::RowMajor>;

Graph meshGraph(int n, const Faces3& faces) {
  std::vector<Eigen::Triplet<double>> t;
  std::set<std::pair<int, int>> edges;
  for (Eigen::Index f = 0; f < faces.rows(); ++f) {
    for (int k = 0; k < 3; ++k) {
      const int a = faces(f, k), b = faces(f, (k + 1) % 3);
      if (a != b) edges.emplace(std::min(a, b), std::max(a, b));
    }
  }
  for (const auto& [a, b] : edges) {
    t.emplace_back(a, b, 1.0);
    t.emplace_back(b, a, 1.0);
  }
  Graph g(n, n);
  g.setFromTriplets(t.begin(), t.end());
  return g;
}

// One heavy-edge-matching step; returns the cluster id of every vertex.
std::vector<int> heavyEdgeMatching(const Graph& g, int& num_clusters) {
  const auto n = static_cast<int>(g.rows());
  std::vector<double> degree(static_cast<std::size_t>(n), 0.0);
  for (int i = 0; i < n; ++i) {
    for (Graph::InnerIterator it(g, i); it; ++it) degree[static_cast<std::size_t>(i)] += it.value();
  }
  std::vector<int> order(static_cast<std::size_t>(n));
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    return degree[static_cast<std::size_t>(a)] < degree[static_cast<std::size_t>(b)];
  });
  std::vector<int> cluster(static_cast<std::size_t>(n), -1);
  num_clusters = 0;
  for (const int v : order) {
    if (cluster[static_cast<std::size_t>(v)] >= 0) continue;
    cluster[static_cast<std::size_t>(v)] = num_clusters;
    int best = -1;
    double best_score = 0.0;
    for (Graph::InnerIterator it(g, v); it; ++it) {
      const auto w = static_cast<int>(it.col());
      if (w == v || cluster[static_cast<std::size_t>(w)] >= 0) continue;
      const double score = it.value() * (1.0 / degree[static_cast<std::size_t>(v)] +
                                         1.0 / degree[static_cast<std::size_t>(w)]);
      if (score > best_score) {  // strict: ties keep the lowest column index
        best_score = score;
        best = w;
      }
    }
    if (best >= 0) cluster[static_cast<std::size_t>(best)] = num_clusters;
    ++num_clusters;
  }
  return cluster;
}

Graph coarsenGraph(const Graph& g, const std::vector<int>& parent, int num_coarse) {
  std::vector<Eigen::Triplet<double>> t;
  for (int i = 0; i < g.rows(); ++i) {
    for (Graph::InnerIterator it(g, i); it; ++it) {
      t.emplace_back(parent[static_cast<std::size_t>(i)],
                     parent[static_cast<std::size_t>(it.col())], it.value());
    }
  }
  Graph c(num_coarse, num_coarse);
  c.setFromTriplets(t.begin(), t.end());
  return c;
}

Faces3 coarsenFaces(const Faces3& faces, const std::vector<int>& parent) {
  std::vector<int> flat;
  std::set<std::array<int, 3>> seen;
  for (Eigen::Index f = 0; f < faces.rows(); ++f) {
    const std::array<int, 3> t = {parent[static_cast<std::size_t>(faces(f, 0))],
                                  parent[static_cast<std::size_t>(faces(f, 1))],
                                  parent[static_cast<std::size_t>(faces(f, 2))]};
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) continue;
    std::array<int, 3> key = t;
    std::sort(key.begin(), key.end());
    if (!seen.insert(key).second) continue;
    flat.insert(flat.end(), t.begin(), t.end());
  }
  return Eigen::Map<Faces3>(flat.data(), static_cast<Eigen::Index>(flat.size() / 3), 3);
}

}  // namespace

MeshHierarchy MeshHierarchy::build(int num_vertices, const Faces3& faces, int num_levels) {
  if (num_levels < 1) throw InputError("MeshHierarchy: at least one level is needed");
  std::vector<HierarchyLevel> levels(1);
  levels[0].num_vertices = num_vertices;
  levels[0].faces = faces;
  Graph g = meshGraph(num_vertices, faces);
  for (int l = 1; l < num_levels; ++l) {
    HierarchyLevel next;
    next.parent = heavyEdgeMatching(g, next.num_vertices);
    next.faces = coarsenFaces(levels.back().faces, next.parent);
    g = coarsenGraph(g, next.parent, next.num_vertices);
    levels.push_back(std::move(next));
  }
  return fromLevels(std::move(levels));
}

MeshHierarchy MeshHierarchy::fromLevels(std::vector<HierarchyLevel> levels) {
  MeshHierarchy h;
  if (levels.empty()) return h;
  const HierarchyLevel& base = levels[0];
  if (base.faces.size() > 0 &&
      (base.faces.minCoeff() < 0 || base.faces.maxCoeff() >= base.num_vertices)) {
    throw InputError("hierarchy level 0: face index out of range");
  }
  h.graphs_.push_back(meshGraph(base.num_vertices, base.faces));
  for (std::size_t l = 1; l < levels.size(); ++l) {
    const HierarchyLevel& fine = levels[l - 1];
    const HierarchyLevel& lv = levels[l];
    if (lv.parent.size() != static_cast<std::size_t>(fine.num_vertices)) {
      throw InputError(fmt::format("hierarchy level {}: {} parents for {} finer vertices", l,
                                   lv.parent.size(), fine.num_vertices));
    }
    std::vector<int> children(static_cast<std::size_t>(lv.num_vertices), 0);
    for (const int p : lv.parent) {
      if (p < 0 || p >= lv.num_vertices)
        throw InputError(fmt::format("hierarchy level {}: parent {} out of range", l, p));
      ++children[static_cast<std::size_t>(p)];
    }
    for (int c = 0; c < lv.num_vertices; ++c) {
      const int k = children[static_cast<std::size_t>(c)];
      if (k < 1 || k > 2)
        throw InputError(fmt::format("hierarchy level {}: vertex {} has {} children", l, c, k));
    }
    if (lv.faces.size() > 0 &&
        (lv.faces.minCoeff() < 0 || lv.faces.maxCoeff() >= lv.num_vertices)) {
      throw InputError(fmt::format("hierarchy level {}: face index out of range", l));
    }
    h.graphs_.push_back(coarsenGraph(h.graphs_.back(), lv.parent, lv.num_vertices));
  }
  h.levels_ = std::move(levels);
  return h;
}

Eigen::SparseMatrix<double, Eigen::RowMajor> MeshHierarchy::normalizedAdjacency(int l) const {
  const Graph& g = graphs_.at(static_cast<std::size_t>(l));
  std::vector<Eigen::Triplet<double>> t;
  for (int i = 0; i < g.rows(); ++i) {
    std::vector<int> cols{i};
    for (Graph::InnerIterator it(g, i); it; ++it) {
      if (it.col() != i && it.value() != 0) cols.push_back(static_cast<int>(it.col()));
    }
    const double w = 1.0 / static_cast<double>(cols.size());
    for (const int c : cols) t.emplace_back(i, c, w);
  }
  Eigen::SparseMatrix<double, Eigen::RowMajor> a(g.rows(), g.cols());
  a.setFromTriplets(t.begin(), t.end());
  return a;
}

std::vector<int> MeshHierarchy::mapToLevel(int l) const {
  std::vector<int> map(static_cast<std::size_t>(levels_.at(0).num_vertices));
  std::iota(map.begin(), map.end(), 0);
  for (int k = 1; k <= l; ++k) {
    for (int& m : map)
      m = levels_.at(static_cast<std::size_t>(k)).parent[static_cast<std::size_t>(m)];
  }
  return map;
}

Points3 MeshHierarchy::coarsen(const Points3& level0, int l) const {
  Points3 current = level0;
  for (int k = 1; k <= l; ++k) {
    const HierarchyLevel& lv = levels_.at(static_cast<std::size_t>(k));
    Points3 next = Points3::Zero(lv.num_vertices, 3);
    Eigen::VectorXd count = Eigen::VectorXd::Zero(lv.num_vertices);
    for (std::size_t i = 0; i < lv.parent.size(); ++i) {
      next.row(lv.parent[i]) += current.row(static_cast<Eigen::Index>(i));
      count[lv.parent[i]] += 1.0;
    }
    for (Eigen::Index i = 0; i < next.rows(); ++i) next.row(i) /= count[i];
    current = std::move(next);
  }
  return current;
}

}  // namespace hmr

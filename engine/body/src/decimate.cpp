#include "hmr/body/decimate.h"

#include <fmt/format.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <map>
#include <queue>
#include <tuple>

#include "hmr/core/error.h"

namespace hmr {

double triangleQuality(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                       const Eigen::Vector3d& c) {
  const double area2 = (b - a).cross(c - a).norm();  // twice the area
  const double sum = (b - a).squaredNorm() + (c - b).squaredNorm() + (a - c).squaredNorm();
  return sum > 0 ? 2.0 * std::sqrt(3.0) * area2 / sum : 0.0;
}

namespace {

using Quadric = Eigen::Matrix4d;

class Collapser {
 public:
  Collapser(const Points3& vertices, const Faces3& faces, const std::vector<int>& mirror,
            const DecimateOptions& options)
      : p_(vertices), options_(options), mirror_(mirror) {
    const auto n = static_cast<std::size_t>(vertices.rows());
    if (mirror_.empty()) {
      mirror_.resize(n);
      for (std::size_t i = 0; i < n; ++i) mirror_[i] = static_cast<int>(i);
      symmetric_ = false;
    }
    faces_.resize(static_cast<std::size_t>(faces.rows()));
    vertex_faces_.resize(n);
    quadrics_.assign(n, Quadric::Zero());
    alive_.assign(n, true);
    std::map<std::pair<int, int>, int> edge_use;
    for (Eigen::Index f = 0; f < faces.rows(); ++f) {
      auto& t = faces_[static_cast<std::size_t>(f)];
      for (int k = 0; k < 3; ++k) {
        t[static_cast<std::size_t>(k)] = faces(f, k);
        vertex_faces_[static_cast<std::size_t>(faces(f, k))].push_back(static_cast<int>(f));
        const int a = faces(f, k), b = faces(f, (k + 1) % 3);
        ++edge_use[{std::min(a, b), std::max(a, b)}];
      }
      const Eigen::Vector3d a = pos(t[0]), b = pos(t[1]), c = pos(t[2]);
      const Eigen::Vector3d cross = (b - a).cross(c - a);
      const double area = 0.5 * cross.norm();
      if (area <= 0) continue;
      const Eigen::Vector3d normal = cross.normalized();
      Eigen::Vector4d plane;
      plane << normal, -normal.dot(a);
      for (const int v : t)
        quadrics_[static_cast<std::size_t>(v)] += area * plane * plane.transpose();
    }
    for (const auto& [edge, count] : edge_use) {
      if (count != 2) {
        throw InputError(
            fmt::format("mesh is not closed and manifold: edge ({}, {}) is used by {} faces",
                        edge.first, edge.second, count));
      }
    }
    face_alive_.assign(faces_.size(), true);
    alive_count_ = static_cast<int>(n);
  }

  DecimateResult run() {
    for (const auto& [u, v] : allHalfEdges()) push(u, v);
    while (alive_count_ > options_.target_vertices && !queue_.empty()) {
      const auto [cost, u, v] = queue_.top();
      queue_.pop();
      if (!alive_[static_cast<std::size_t>(u)] || !alive_[static_cast<std::size_t>(v)]) continue;
      if (!adjacent(u, v)) continue;
      const double now = collapseCost(u, v);
      if (now > cost + 1e-12 * (1 + std::abs(cost))) {  // stale entry: re-queue with the new cost
        queue_.emplace(now, u, v);
        continue;
      }
      tryCollapsePair(u, v);
    }
    return result();
  }

 private:
  using Entry = std::tuple<double, int, int>;
  using Triangle = std::array<int, 3>;

  Eigen::Vector3d pos(int v) const { return p_.row(v).transpose(); }
  int mirrorOf(int v) const { return mirror_[static_cast<std::size_t>(v)]; }

  std::vector<std::pair<int, int>> allHalfEdges() const {
    std::vector<std::pair<int, int>> edges;
    for (const auto& t : faces_) {
      for (int k = 0; k < 3; ++k) {
        edges.emplace_back(t[static_cast<std::size_t>(k)],
                           t[static_cast<std::size_t>((k + 1) % 3)]);
        edges.emplace_back(t[static_cast<std::size_t>((k + 1) % 3)],
                           t[static_cast<std::size_t>(k)]);
      }
    }
    return edges;
  }

  std::vector<int> neighbours(int v) const {
    std::vector<int> out;
    for (const int f : vertex_faces_[static_cast<std::size_t>(v)]) {
      for (const int w : faces_[static_cast<std::size_t>(f)]) {
        if (w != v) out.push_back(w);
      }
    }
    std::sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
    return out;
  }

  bool adjacent(int u, int v) const {
    for (const int f : vertex_faces_[static_cast<std::size_t>(u)]) {
      const auto& t = faces_[static_cast<std::size_t>(f)];
      if (t[0] == v || t[1] == v || t[2] == v) return true;
    }
    return false;
  }

  double collapseCost(int u, int v) const {
    Eigen::Vector4d x;
    x << pos(v), 1.0;
    const Quadric q =
        quadrics_[static_cast<std::size_t>(u)] + quadrics_[static_cast<std::size_t>(v)];
    return std::max(0.0, x.dot(q * x)) + options_.length_weight * (pos(u) - pos(v)).squaredNorm();
  }

  void push(int u, int v) {
    if (!pairAllowed(u, v)) return;
    queue_.emplace(collapseCost(u, v), u, v);
  }

  // Which collapses keep the mirror symmetry possible: centre-line vertices collapse only along
  // the centre line; other collapses come in disjoint mirror pairs.
  bool pairAllowed(int u, int v) const {
    if (!symmetric_) return true;
    const int mu = mirrorOf(u), mv = mirrorOf(v);
    if (mu == u || mv == v) return mu == u && mv == v;
    return mu != v;  // an edge crossing the centre line has no mirror partner
  }

  bool collapseValid(int u, int v) const {
    // Link condition: the common neighbours of u and v are exactly the two opposite vertices.
    const std::vector<int> nu = neighbours(u), nv = neighbours(v);
    std::vector<int> common;
    std::set_intersection(nu.begin(), nu.end(), nv.begin(), nv.end(), std::back_inserter(common));
    if (common.size() != 2) return false;
    if (nu.size() <= 3 || nv.size() <= 3) return false;
    for (const int f : vertex_faces_[static_cast<std::size_t>(u)]) {
      const auto& t = faces_[static_cast<std::size_t>(f)];
      if (t[0] == v || t[1] == v || t[2] == v) continue;  // this face disappears
      std::array<Eigen::Vector3d, 3> before, after;
      for (std::size_t k = 0; k < 3; ++k) {
        before[k] = pos(t[k]);
        after[k] = t[k] == u ? pos(v) : pos(t[k]);
      }
      const Eigen::Vector3d n0 = (before[1] - before[0]).cross(before[2] - before[0]);
      const Eigen::Vector3d n1 = (after[1] - after[0]).cross(after[2] - after[0]);
      if (n1.norm() <= 0 || n0.normalized().dot(n1.normalized()) < 0.5) return false;
      if (triangleQuality(after[0], after[1], after[2]) < options_.min_quality) return false;
    }
    return true;
  }

  void collapse(int u, int v) {
    for (const int f : vertex_faces_[static_cast<std::size_t>(u)]) {
      auto& t = faces_[static_cast<std::size_t>(f)];
      if (t[0] == v || t[1] == v || t[2] == v) {
        face_alive_[static_cast<std::size_t>(f)] = false;
        for (const int w : t) {
          if (w == u) continue;
          auto& list = vertex_faces_[static_cast<std::size_t>(w)];
          list.erase(std::remove(list.begin(), list.end(), f), list.end());
        }
      } else {
        for (int& w : t) {
          if (w == u) w = v;
        }
        vertex_faces_[static_cast<std::size_t>(v)].push_back(f);
      }
    }
    vertex_faces_[static_cast<std::size_t>(u)].clear();
    quadrics_[static_cast<std::size_t>(v)] += quadrics_[static_cast<std::size_t>(u)];
    alive_[static_cast<std::size_t>(u)] = false;
    --alive_count_;
    for (const int w : neighbours(v)) {
      push(v, w);
      push(w, v);
    }
  }

  void tryCollapsePair(int u, int v) {
    if (!pairAllowed(u, v) || !collapseValid(u, v)) return;
    const int mu = mirrorOf(u), mv = mirrorOf(v);
    if (!symmetric_ || (mu == u && mv == v)) {
      collapse(u, v);
      return;
    }
    // The two collapses must not touch each other's neighbourhood, so that doing the first
    // cannot change whether the second is valid.
    std::vector<int> ring = neighbours(u);
    const std::vector<int> ring_v = neighbours(v);
    ring.insert(ring.end(), ring_v.begin(), ring_v.end());
    for (const int w : ring) {
      if (w == mu || w == mv) return;
    }
    if (!adjacent(mu, mv) || !collapseValid(mu, mv)) return;
    collapse(u, v);
    collapse(mu, mv);
  }

  DecimateResult result() const {
    DecimateResult out;
    std::vector<int> remap(alive_.size(), -1);
    for (std::size_t i = 0; i < alive_.size(); ++i) {
      if (alive_[i]) {
        remap[i] = static_cast<int>(out.kept.size());
        out.kept.push_back(static_cast<int>(i));
      }
    }
    std::vector<int> flat;
    for (std::size_t f = 0; f < faces_.size(); ++f) {
      if (!face_alive_[f]) continue;
      for (const int w : faces_[f]) flat.push_back(remap[static_cast<std::size_t>(w)]);
    }
    out.faces = Eigen::Map<Faces3>(flat.data(), static_cast<Eigen::Index>(flat.size() / 3), 3);
    return out;
  }

  const Points3& p_;
  DecimateOptions options_;
  std::vector<int> mirror_;
  bool symmetric_ = true;
  std::vector<Triangle> faces_;
  std::vector<bool> face_alive_;
  std::vector<std::vector<int>> vertex_faces_;
  std::vector<Quadric> quadrics_;
  std::vector<bool> alive_;
  int alive_count_ = 0;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<>> queue_;
};

}  // namespace

DecimateResult decimateMesh(const Points3& vertices, const Faces3& faces,
                            const std::vector<int>& mirror, const DecimateOptions& options) {
  if (!mirror.empty()) {
    if (mirror.size() != static_cast<std::size_t>(vertices.rows())) {
      throw InputError("decimateMesh: mirror map size differs from the vertex count");
    }
    for (std::size_t i = 0; i < mirror.size(); ++i) {
      const int m = mirror[i];
      if (m < 0 || m >= vertices.rows() ||
          mirror[static_cast<std::size_t>(m)] != static_cast<int>(i)) {
        throw InputError(
            fmt::format("decimateMesh: mirror map is not an involution at vertex {}", i));
      }
    }
  }
  return Collapser(vertices, faces, mirror, options).run();
}

}  // namespace hmr

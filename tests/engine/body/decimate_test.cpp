#include "hmr/body/decimate.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <map>
#include <set>

#include "hmr/core/error.h"
#include "synthetic_model.h"

namespace hmr {
namespace {

// Every edge is shared by exactly two faces, and V - E + F = 2.
void expectClosedGenusZero(const Faces3& faces, Eigen::Index vertices) {
  std::map<std::pair<int, int>, int> use;
  std::set<int> used;
  for (Eigen::Index f = 0; f < faces.rows(); ++f) {
    for (int k = 0; k < 3; ++k) {
      const int a = faces(f, k), b = faces(f, (k + 1) % 3);
      ++use[{std::min(a, b), std::max(a, b)}];
      used.insert(a);
    }
  }
  for (const auto& [e, n] : use) EXPECT_EQ(n, 2) << e.first << "-" << e.second;
  EXPECT_EQ(static_cast<Eigen::Index>(used.size()), vertices);
  EXPECT_EQ(vertices - static_cast<Eigen::Index>(use.size()) + faces.rows(), 2);
}

TEST(Decimate, KeepsAClosedMirrorSymmetricSubset) {
  const test::SimpleMesh sphere = test::icosphere(4);  // 2562 vertices
  DecimateOptions o;
  o.target_vertices = 1000;
  const DecimateResult r = decimateMesh(sphere.vertices, sphere.faces, sphere.mirror, o);
  EXPECT_NEAR(static_cast<double>(r.kept.size()), 1000.0, 2.0);
  EXPECT_TRUE(std::is_sorted(r.kept.begin(), r.kept.end()));
  expectClosedGenusZero(r.faces, static_cast<Eigen::Index>(r.kept.size()));
  const std::set<int> kept(r.kept.begin(), r.kept.end());
  for (const int v : r.kept)
    EXPECT_TRUE(kept.count(sphere.mirror[static_cast<std::size_t>(v)])) << v;
  for (Eigen::Index f = 0; f < r.faces.rows(); ++f) {
    const auto p = [&](int k) {
      return Eigen::Vector3d(sphere.vertices.row(r.kept[static_cast<std::size_t>(r.faces(f, k))]));
    };
    EXPECT_GE(triangleQuality(p(0), p(1), p(2)), o.min_quality);
    // Outward orientation is kept on a sphere.
    EXPECT_GT((p(1) - p(0)).cross(p(2) - p(0)).dot(p(0) + p(1) + p(2)), 0);
  }
}

TEST(Decimate, IsDeterministicAndWorksWithoutMirror) {
  const test::SimpleMesh sphere = test::icosphere(3);
  DecimateOptions o;
  o.target_vertices = 300;
  const DecimateResult a = decimateMesh(sphere.vertices, sphere.faces, {}, o);
  const DecimateResult b = decimateMesh(sphere.vertices, sphere.faces, {}, o);
  EXPECT_EQ(a.kept, b.kept);
  EXPECT_EQ(a.faces, b.faces);
  EXPECT_EQ(a.kept.size(), 300u);
  expectClosedGenusZero(a.faces, 300);
}

TEST(Decimate, RejectsOpenMeshesAndBadMirrors) {
  const test::SimpleMesh sphere = test::icosphere(1);
  const Faces3 open = sphere.faces.topRows(sphere.faces.rows() - 1);
  EXPECT_THROW(decimateMesh(sphere.vertices, open, {}, DecimateOptions{}), InputError);
  std::vector<int> bad = sphere.mirror;
  bad[0] = bad[0] == 2 ? 3 : 2;  // no longer an involution
  EXPECT_THROW(decimateMesh(sphere.vertices, sphere.faces, bad, DecimateOptions{}), InputError);
}

TEST(Decimate, TriangleQuality) {
  const Eigen::Vector3d a(0, 0, 0), b(1, 0, 0), c(0.5, std::sqrt(3.0) / 2, 0);
  EXPECT_NEAR(triangleQuality(a, b, c), 1.0, 1e-12);
  EXPECT_NEAR(triangleQuality(a, b, Eigen::Vector3d(2, 0, 0)), 0.0, 1e-12);
}

}  // namespace
}  // namespace hmr

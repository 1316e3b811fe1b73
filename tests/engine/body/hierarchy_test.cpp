#include "hmr/body/hierarchy.h"

#include <gtest/gtest.h>

#include "hmr/core/error.h"
#include "synthetic_model.h"

namespace hmr {
namespace {

TEST(Hierarchy, EveryVertexHasOneParentAndParentsOneOrTwoChildren) {
  const test::SimpleMesh sphere = test::icosphere(4);
  const MeshHierarchy h =
      MeshHierarchy::build(static_cast<int>(sphere.vertices.rows()), sphere.faces, 10);
  ASSERT_EQ(h.numLevels(), 10);
  for (int l = 1; l < h.numLevels(); ++l) {
    const HierarchyLevel& lv = h.level(l);
    ASSERT_EQ(lv.parent.size(), static_cast<std::size_t>(h.level(l - 1).num_vertices));
    std::vector<int> children(static_cast<std::size_t>(lv.num_vertices), 0);
    for (const int p : lv.parent) {
      ASSERT_GE(p, 0);
      ASSERT_LT(p, lv.num_vertices);
      ++children[static_cast<std::size_t>(p)];
    }
    for (const int c : children) EXPECT_TRUE(c == 1 || c == 2);
    EXPECT_LT(lv.num_vertices, h.level(l - 1).num_vertices);
    EXPECT_GT(lv.faces.rows(), 0);
    EXPECT_LT(lv.faces.maxCoeff(), lv.num_vertices);
  }
}

TEST(Hierarchy, CoarsePositionsAreMeansOfChildren) {
  const test::SimpleMesh sphere = test::icosphere(3);
  const MeshHierarchy h =
      MeshHierarchy::build(static_cast<int>(sphere.vertices.rows()), sphere.faces, 4);
  const Points3 l1 = h.coarsen(sphere.vertices, 1);
  const Points3 l2 = h.coarsen(sphere.vertices, 2);
  Points3 expected = Points3::Zero(h.level(2).num_vertices, 3);
  Eigen::VectorXd n = Eigen::VectorXd::Zero(h.level(2).num_vertices);
  for (std::size_t i = 0; i < h.level(2).parent.size(); ++i) {
    expected.row(h.level(2).parent[i]) += l1.row(static_cast<Eigen::Index>(i));
    n[h.level(2).parent[i]] += 1;
  }
  for (Eigen::Index i = 0; i < expected.rows(); ++i) expected.row(i) /= n[i];
  EXPECT_TRUE(l2.isApprox(expected, 1e-12));
  // mapToLevel agrees with the parent chain.
  const std::vector<int> map = h.mapToLevel(2);
  for (std::size_t i = 0; i < map.size(); ++i) {
    EXPECT_EQ(map[i], h.level(2).parent[static_cast<std::size_t>(h.level(1).parent[i])]);
  }
}

TEST(Hierarchy, NormalizedAdjacencyRowsSumToOneAndIncludeSelf) {
  const test::SimpleMesh sphere = test::icosphere(2);
  const MeshHierarchy h =
      MeshHierarchy::build(static_cast<int>(sphere.vertices.rows()), sphere.faces, 3);
  for (int l = 0; l < 3; ++l) {
    const auto a = h.normalizedAdjacency(l);
    for (Eigen::Index i = 0; i < a.rows(); ++i) {
      EXPECT_NEAR(a.row(i).sum(), 1.0, 1e-12);
      EXPECT_GT(a.coeff(i, i), 0.0);
    }
  }
  // Level 0 of an icosphere: 12 vertices of degree 5, the others degree 6.
  const auto a0 = h.normalizedAdjacency(0);
  EXPECT_NEAR(a0.coeff(0, 0), 1.0 / 6.0, 1e-12);
  EXPECT_NEAR(a0.coeff(20, 20), 1.0 / 7.0, 1e-12);
}

TEST(Hierarchy, IsDeterministicAndValidatesStoredLevels) {
  const test::SimpleMesh sphere = test::icosphere(3);
  const int n = static_cast<int>(sphere.vertices.rows());
  const MeshHierarchy a = MeshHierarchy::build(n, sphere.faces, 6);
  const MeshHierarchy b = MeshHierarchy::build(n, sphere.faces, 6);
  for (int l = 1; l < 6; ++l) {
    EXPECT_EQ(a.level(l).parent, b.level(l).parent);
    EXPECT_EQ(a.level(l).faces, b.level(l).faces);
  }
  std::vector<HierarchyLevel> levels = a.levels();
  levels[2].parent[0] = levels[2].num_vertices + 3;
  EXPECT_THROW(MeshHierarchy::fromLevels(levels), InputError);
  levels = a.levels();
  levels[1].parent.pop_back();
  EXPECT_THROW(MeshHierarchy::fromLevels(levels), InputError);
}

}  // namespace
}  // namespace hmr

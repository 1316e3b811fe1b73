// The OpenBody model as built by the project (build/resources/openbody.npz).
#include "hmr/body/openbody.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <map>
#include <numbers>

#include "hmr/body/model_npz.h"
#include "hmr/core/error.h"
#include "shared_dirs.h"
#include "test_util.h"

namespace hmr {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

const BodyModel& openBody() {
  static const BodyModel model = loadBodyModel(HMR_TEST_MODEL);
  return model;
}

// Number of mesh triangles a ray from `origin` along `dir` crosses (Moller-Trumbore).
int crossings(const Points3& v, const Faces3& f, const Eigen::Vector3d& origin,
              const Eigen::Vector3d& dir) {
  int n = 0;
  for (Eigen::Index i = 0; i < f.rows(); ++i) {
    const Eigen::Vector3d a = v.row(f(i, 0)), b = v.row(f(i, 1)), c = v.row(f(i, 2));
    const Eigen::Vector3d e1 = b - a, e2 = c - a, p = dir.cross(e2);
    const double det = e1.dot(p);
    if (std::abs(det) < 1e-14) continue;
    const Eigen::Vector3d s = origin - a;
    const double u = s.dot(p) / det;
    if (u < 0 || u > 1) continue;
    const Eigen::Vector3d q = s.cross(e1);
    const double w = dir.dot(q) / det;
    if (w < 0 || u + w > 1) continue;
    if (e2.dot(q) / det > 0) ++n;
  }
  return n;
}

TEST(OpenBody, IsAClosedGenusZeroMeshOfAbout6900Vertices) {
  const BodyModelData& d = openBody().data();
  EXPECT_NEAR(openBody().numVertices(), 6890, 689);
  EXPECT_EQ(openBody().numBetas(), 10);
  std::map<std::pair<int, int>, int> use;
  for (Eigen::Index f = 0; f < d.faces.rows(); ++f) {
    for (int k = 0; k < 3; ++k) {
      const int a = d.faces(f, k), b = d.faces(f, (k + 1) % 3);
      ++use[{std::min(a, b), std::max(a, b)}];
    }
  }
  for (const auto& [e, n] : use) ASSERT_EQ(n, 2) << "edge " << e.first << "-" << e.second;
  EXPECT_EQ(openBody().numVertices() - static_cast<long>(use.size()) + d.faces.rows(), 2);
}

TEST(OpenBody, ZeroPoseEqualsTheTemplate) {
  const BodyOutput out = openBody().forward(BodyParams{});
  EXPECT_TRUE(out.vertices.isApprox(openBody().data().v_template, 1e-12));
}

TEST(OpenBody, WeightsAndRegressorAreConvex) {
  const BodyModelData& d = openBody().data();
  for (Eigen::Index i = 0; i < d.weights.rows(); ++i) {
    ASSERT_NEAR(d.weights.row(i).sum(), 1.0, 1e-9) << "vertex " << i;
  }
  EXPECT_GE(Eigen::MatrixXd(d.weights).minCoeff(), 0.0);
  for (int k = 0; k < kNumJoints; ++k) {
    EXPECT_NEAR(d.j_regressor.row(k).sum(), 1.0, 1e-9)
        << kSmplJointNames[static_cast<std::size_t>(k)];
  }
  EXPECT_GE(Eigen::MatrixXd(d.j_regressor).minCoeff(), 0.0);
  EXPECT_LT(d.j_regressor.nonZeros(), 24 * 600);
}

TEST(OpenBody, JointsLieInsideTheMesh) {
  const Points3& v = openBody().data().v_template;
  const JointPositions j = openBody().restJoints(Eigen::VectorXd::Zero(10));
  const std::array<Eigen::Vector3d, 3> dirs = {Eigen::Vector3d(0.31, 0.52, 0.79).normalized(),
                                               Eigen::Vector3d(-0.6, 0.1, -0.79).normalized(),
                                               Eigen::Vector3d(0.05, -0.9, 0.43).normalized()};
  for (int k = 0; k < kNumJoints; ++k) {
    int odd = 0;
    for (const auto& d : dirs) odd += crossings(v, openBody().data().faces, j.row(k), d) % 2;
    EXPECT_GE(odd, 2) << kSmplJointNames[static_cast<std::size_t>(k)] << " is outside the body";
  }
}

TEST(OpenBody, MeanBodyIsMirrorSymmetricWithin1mm) {
  const BodyModelData& d = openBody().data();
  ASSERT_EQ(d.mirror.size(), static_cast<std::size_t>(openBody().numVertices()));
  double worst = 0;
  for (Eigen::Index i = 0; i < d.v_template.rows(); ++i) {
    Eigen::RowVector3d m = d.v_template.row(d.mirror[static_cast<std::size_t>(i)]);
    m.x() = -m.x();
    worst = std::max(worst, (d.v_template.row(i) - m).norm());
  }
  EXPECT_LT(worst, 1e-3);
  const JointPositions j = openBody().restJoints(Eigen::VectorXd::Zero(10));
  EXPECT_NEAR(j(16, 0), -j(17, 0), 1e-3);
  EXPECT_NEAR(j(16, 1), j(17, 1), 1e-3);
  EXPECT_NEAR(j(0, 0), 0.0, 1e-3);
}

TEST(OpenBody, StandingHeightStaysHumanOverBetas) {
  for (int k = 0; k < 10; ++k) {
    for (const double s : {-2.0, 2.0}) {
      Eigen::VectorXd b = Eigen::VectorXd::Zero(10);
      b[k] = s;
      const double h = standingHeight(openBody().shapedVertices(b));
      EXPECT_GE(h, 1.45) << "beta " << k << " = " << s;
      EXPECT_LE(h, 2.05) << "beta " << k << " = " << s;
    }
  }
  // The components are ordered by the variance they explain.
  const Eigen::MatrixXd& sd = openBody().data().shapedirs;
  for (int k = 1; k < 10; ++k) EXPECT_LE(sd.col(k).norm(), sd.col(k - 1).norm() * 1.0001);
}

TEST(OpenBody, UsesSmplFrameAndTPose) {
  const JointPositions j = openBody().restJoints(Eigen::VectorXd::Zero(10));
  EXPECT_GT(j(15, 1), j(12, 1));  // y up: head above neck above pelvis above knees
  EXPECT_GT(j(12, 1), j(0, 1));
  EXPECT_GT(j(0, 1), j(4, 1));
  EXPECT_GT(j(1, 0), 0.0);              // x to the body's left
  EXPECT_GT(j(10, 2), j(7, 2) + 0.05);  // z forward: toes ahead of the ankle
  EXPECT_NEAR(j(0, 1), -0.22, 1e-6);    // pelvis where SMPL's is
  // T-pose: shoulder, elbow, wrist and hand along +x, within 2.5 cm (the re-posing straightens
  // the joint-cube skeleton; the regressed joints sit up to ~1.6 cm off that line).
  for (const int k : {18, 20, 22}) {
    EXPECT_NEAR(j(k, 1), j(16, 1), 0.025) << kSmplJointNames[static_cast<std::size_t>(k)];
    EXPECT_NEAR(j(k, 2), j(16, 2), 0.025) << kSmplJointNames[static_cast<std::size_t>(k)];
    EXPECT_GT(j(k, 0), j(16, 0));
  }
}

TEST(OpenBody, ABentKneeBendsBackwardAndAFlexedHipForward) {
  BodyParams p;
  p.pose.row(4) << 90 * kDeg, 0, 0;  // left knee, positive x as in SMPL
  const BodyOutput knee = openBody().forward(p);
  EXPECT_LT(knee.joints(7, 2), knee.joints(4, 2) - 0.3);  // the ankle goes behind the knee
  EXPECT_NEAR(knee.joints(7, 1), knee.joints(4, 1), 0.05);
  p = BodyParams{};
  p.pose.row(1) << -90 * kDeg, 0, 0;  // left hip flexion, negative x as in SMPL
  const BodyOutput hip = openBody().forward(p);
  EXPECT_GT(hip.joints(4, 2), hip.joints(1, 2) + 0.3);  // the knee comes forward
}

TEST(OpenBody, HierarchyCountsAreStableAndStored) {
  const MeshHierarchy& h = openBody().data().hierarchy;
  const std::vector<int> expected = {6889, 3624, 1910, 1014, 544, 291, 155, 83, 45, 24};
  ASSERT_EQ(h.numLevels(), 10);
  for (int l = 0; l < 10; ++l)
    EXPECT_EQ(h.level(l).num_vertices, expected[static_cast<std::size_t>(l)]) << "level " << l;
  const MeshHierarchy fresh =
      MeshHierarchy::build(openBody().numVertices(), openBody().data().faces);
  for (int l = 1; l < 10; ++l) {
    EXPECT_EQ(fresh.level(l).parent, h.level(l).parent);
    EXPECT_EQ(fresh.level(l).faces, h.level(l).faces);
  }
}

TEST(OpenBody, BuildIsDeterministic) {
  HMR_SKIP_WITHOUT_SHARED_ASSETS();
  OpenBodyOptions o;
  o.assets_dir = HMR_TEST_ASSETS;
  o.shape_samples = 30;
  o.target_vertices = 3000;
  OpenBodyReport report;
  const BodyModelData a = buildOpenBody(o, &report);
  const BodyModelData b = buildOpenBody(o);
  EXPECT_EQ(a.v_template, b.v_template);
  EXPECT_EQ(a.faces, b.faces);
  EXPECT_EQ(a.shapedirs, b.shapedirs);
  EXPECT_TRUE(a.j_regressor.isApprox(b.j_regressor, 0.0));
  EXPECT_EQ(a.mirror, b.mirror);
  EXPECT_EQ(report.input_vertices, 13380);
  EXPECT_NEAR(report.vertices, 3000, 1);
  EXPECT_GT(report.min_triangle_quality, 0.05);
  EXPECT_LT(report.regressor_rms_mm, 10.0);
}

TEST(OpenBody, MissingOrBrokenAssetsGiveOneClearError) {
  OpenBodyOptions o;
  o.assets_dir = "/nonexistent/makehuman";
  HMR_EXPECT_THROW_WITH(buildOpenBody(o), InputError,
                        "MakeHuman asset folder '/nonexistent/makehuman' does not exist");
  test::TempDir dir;
  o.assets_dir = dir.path();
  HMR_EXPECT_THROW_WITH(buildOpenBody(o), InputError, "'3dobjs/base.obj' is missing");
  o.shape_samples = 3;
  HMR_EXPECT_THROW_WITH(buildOpenBody(o), InputError,
                        "OpenBody options: shape_samples must be >= 20 (got 3)");
}

}  // namespace
}  // namespace hmr

// Linear blend skinning on the synthetic stick model: every octahedron is rigidly attached to
// its joint, so posed positions can be computed by hand.
#include <gtest/gtest.h>

#include <numbers>

#include "hmr/body/model_npz.h"
#include "hmr/body/rotation.h"
#include "synthetic_model.h"
#include "test_util.h"

namespace hmr {
namespace {

class Lbs : public ::testing::Test {
 protected:
  void SetUp() override {
    test::StickModelOptions o;
    o.posedirs = true;
    test::writeStickModelNpz(dir_ / "stick.npz", o);
    model_ = std::make_unique<BodyModel>(loadBodyModel(dir_ / "stick.npz"));
  }
  // Rows of joint k's octahedron.
  static Eigen::Index first(int k) { return 6 * k; }

  test::TempDir dir_;
  std::unique_ptr<BodyModel> model_;
};

TEST_F(Lbs, ZeroPoseGivesTheShapedTemplate) {
  BodyParams p;
  EXPECT_TRUE(model_->forward(p).vertices.isApprox(model_->data().v_template, 1e-12));
  p.betas = Eigen::VectorXd::LinSpaced(10, -2, 2);
  const BodyOutput out = model_->forward(p);
  EXPECT_TRUE(out.vertices.isApprox(model_->shapedVertices(p.betas), 1e-12));
  EXPECT_TRUE(out.joints.isApprox(model_->restJoints(p.betas), 1e-12));
  // The joints are the regression of the shaped rest mesh.
  EXPECT_TRUE(model_->regressJoints(model_->shapedVertices(p.betas)).isApprox(out.joints, 1e-12));
}

TEST_F(Lbs, GlobalOrientationAndTranslationMoveEverythingRigidly) {
  BodyParams p;
  p.pose.row(0) << 0.3, -1.2, 0.5;
  p.transl << 1, 2, -3;
  ForwardOptions no_blend;
  no_blend.pose_blend_shapes = false;
  const BodyOutput out = model_->forward(p, no_blend);
  const Eigen::Matrix3d r = axisAngleToMatrix(p.pose.row(0).transpose());
  const Eigen::RowVector3d j0 = model_->restJoints(p.betas).row(0);
  const Points3 expected =
      (((model_->data().v_template.rowwise() - j0) * r.transpose()).rowwise() + j0).rowwise() +
      p.transl.transpose();
  EXPECT_TRUE(out.vertices.isApprox(expected, 1e-12));
  EXPECT_TRUE(test::IsNearRotation(out.rotations[15], r, 1e-12));
}

TEST_F(Lbs, AJointRotationMovesItsSubtreeAboutTheJoint) {
  BodyParams p;
  const Eigen::Vector3d elbow_aa(0, 0, std::numbers::pi / 2);
  p.pose.row(18) = elbow_aa.transpose();  // left elbow
  ForwardOptions no_blend;
  no_blend.pose_blend_shapes = false;
  const BodyOutput out = model_->forward(p, no_blend);
  const Points3& rest = model_->data().v_template;
  const Eigen::Matrix3d r = axisAngleToMatrix(elbow_aa);
  const Eigen::RowVector3d elbow = model_->restJoints(p.betas).row(18);
  for (const int k : {20, 22}) {  // wrist and hand follow the elbow
    for (Eigen::Index i = first(k); i < first(k) + 6; ++i) {
      const Eigen::RowVector3d expected =
          (r * (rest.row(i) - elbow).transpose()).transpose() + elbow;
      EXPECT_TRUE(out.vertices.row(i).isApprox(expected, 1e-12)) << "joint " << k;
    }
  }
  for (const int k : {0, 16, 19, 21, 4}) {  // the rest stays
    EXPECT_TRUE(out.vertices.middleRows(first(k), 6).isApprox(rest.middleRows(first(k), 6), 1e-12))
        << "joint " << k;
  }
  // Rigid attachment: posed joints equal the joints regressed from the posed mesh.
  EXPECT_TRUE(model_->regressJoints(out.vertices).isApprox(out.joints, 1e-12));
}

TEST_F(Lbs, PoseBlendShapesAddPosedirsTimesRotationFeatures) {
  BodyParams p;
  p.pose.row(5) << 0.7, 0.1, -0.2;  // right knee: the octahedron of joint 5 rotates
  const BodyOutput with = model_->forward(p);
  ForwardOptions no_blend;
  no_blend.pose_blend_shapes = false;
  const BodyOutput without = model_->forward(p, no_blend);
  const Eigen::Matrix3d d =
      axisAngleToMatrix(p.pose.row(5).transpose()) - Eigen::Matrix3d::Identity();
  Eigen::VectorXd features = Eigen::VectorXd::Zero(207);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) features[9 * 4 + 3 * i + j] = d(i, j);
  const Eigen::VectorXd offsets = model_->data().posedirs * features;
  // A vertex of joint 0 (pelvis, unrotated) moves by exactly its offset.
  for (Eigen::Index i = 0; i < 6; ++i) {
    EXPECT_TRUE((with.vertices.row(i) - without.vertices.row(i))
                    .isApprox(offsets.segment(3 * i, 3).transpose(), 1e-12));
  }
}

TEST_F(Lbs, BatchEqualsSingleAndJointsOnlyMatches) {
  std::vector<BodyParams> batch(3);
  batch[1].pose.row(1) << 0.5, 0, 0;
  batch[2].betas = Eigen::VectorXd::Ones(10);
  const auto outs = model_->forward(batch);
  ForwardOptions joints_only;
  joints_only.vertices = false;
  for (std::size_t i = 0; i < batch.size(); ++i) {
    EXPECT_TRUE(outs[i].vertices.isApprox(model_->forward(batch[i]).vertices));
    EXPECT_TRUE(model_->forward(batch[i], joints_only).joints.isApprox(outs[i].joints));
  }
}

}  // namespace
}  // namespace hmr

#include "hmr/sim/bvh.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <numbers>

#include "hmr/core/error.h"
#include "test_util.h"

namespace hmr {
namespace {

const char* kChain = R"(HIERARCHY
ROOT Hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation
  JOINT Knee
  {
    OFFSET 0 -2 0
    CHANNELS 3 Zrotation Yrotation Xrotation
    End Site
    {
      OFFSET 0 -2 0
    }
  }
}
MOTION
Frames: 2
Frame Time: 0.5
0 0 0 0 0 0 0 0 0
1 2 3 90 0 0 0 0 90
)";

TEST(Bvh, ParsesAHandWrittenChain) {
  const BvhMotion m = parseBvh(kChain, "chain.bvh");
  ASSERT_EQ(m.joints.size(), 2u);
  EXPECT_EQ(m.joints[1].name, "Knee");
  EXPECT_EQ(m.joints[1].parent, 0);
  EXPECT_EQ(m.joints[1].first_channel, 6);
  EXPECT_EQ(m.numFrames(), 2);
  EXPECT_DOUBLE_EQ(m.frame_time, 0.5);
  EXPECT_EQ(m.find("Knee"), 1);
  EXPECT_EQ(m.find("Elbow"), -1);
}

TEST(Bvh, ForwardKinematicsComposesChannelsInOrder) {
  const BvhMotion m = parseBvh(kChain, "chain.bvh");
  std::vector<Eigen::Matrix3d> r;
  std::vector<Eigen::Vector3d> p;
  m.pose(0, r, p);
  EXPECT_TRUE(p[1].isApprox(Eigen::Vector3d(0, -2, 0)));
  m.pose(1, r, p);
  // Root at (1, 2, 3) turned 90 degrees about z: the knee offset (0, -2, 0) becomes (2, 0, 0).
  EXPECT_TRUE(p[0].isApprox(Eigen::Vector3d(1, 2, 3)));
  EXPECT_TRUE(p[1].isApprox(Eigen::Vector3d(3, 2, 3), 1e-12));
  const Eigen::Matrix3d expected =
      r[0] * Eigen::AngleAxisd(std::numbers::pi / 2, Eigen::Vector3d::UnitX()).toRotationMatrix();
  EXPECT_TRUE(test::IsNearRotation(r[1], expected, 1e-12));
}

TEST(Bvh, MalformedFilesNameTheLine) {
  HMR_EXPECT_THROW_WITH(parseBvh("", "e.bvh"), InputError, "e.bvh: empty BVH file");
  HMR_EXPECT_THROW_WITH(parseBvh("HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 x\n", "o.bvh"), InputError,
                        "o.bvh:4: expected a number, found 'x'");
  std::string bad = kChain;
  bad.replace(bad.find("Zrotation Yrotation"), 9, "Qrotation");
  HMR_EXPECT_THROW_WITH(parseBvh(bad, "c.bvh"), InputError, "c.bvh:5: unknown channel 'Qrotation'");
  std::string cut = kChain;
  cut.resize(cut.size() - 6);
  HMR_EXPECT_THROW_WITH(parseBvh(cut, "t.bvh"), InputError, "ends in frame 1 of 2");
  std::string frames = kChain;
  frames.replace(frames.find("Frames: 2"), 9, "Frames: -4");
  HMR_EXPECT_THROW_WITH(parseBvh(frames, "f.bvh"), InputError, "implausible frame count -4");
  HMR_EXPECT_THROW_WITH(parseBvh(std::string(kChain) + "7 7\n", "x.bvh"), InputError,
                        "extra data after 2 frames");
  HMR_EXPECT_THROW_WITH(readBvh("/no/such.bvh"), InputError, "/no/such.bvh: cannot open");
}

}  // namespace
}  // namespace hmr

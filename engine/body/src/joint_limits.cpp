#include "hmr/body/joint_limits.h"

#include <algorithm>

#include "hmr/body/body_model.h"

namespace hmr {
namespace {

// Limits of the axis-angle components of left-side and centre joints, radians, SMPL local frame
// (x left, y up, z forward at rest). Right joints use the mirror image.
using Limit = JointLimit;
std::array<Limit, kNumJoints> leftLimits() {
  std::array<Limit, kNumJoints> l;
  const auto set = [&](int k, Eigen::Vector3d lo, Eigen::Vector3d hi) {
    l[static_cast<std::size_t>(k)] = {lo, hi};
  };
  const double inf = 10.0;
  set(0, {-inf, -inf, -inf}, {inf, inf, inf});
  set(1, {-2.3, -0.8, -0.5}, {0.6, 0.8, 1.0});     // hip: flexion is -x
  set(4, {0.0, -0.15, -0.15}, {2.5, 0.15, 0.15});  // knee: flexion is +x
  set(7, {-0.6, -0.4, -0.4}, {0.9, 0.4, 0.4});     // ankle
  set(10, {-0.5, -0.2, -0.2}, {0.5, 0.2, 0.2});    // toes
  for (const int k : {3, 6, 9})
    set(k, {-0.35, -0.45, -0.3}, {0.75, 0.45, 0.3});  // spine: forward is +x
  set(12, {-0.5, -0.7, -0.4}, {0.6, 0.7, 0.4});
  set(15, {-0.5, -0.7, -0.4}, {0.6, 0.7, 0.4});
  set(13, {-0.3, -0.4, -0.4}, {0.3, 0.4, 0.4});  // collar
  set(16, {-1.6, -1.6, -1.6}, {1.6, 1.2, 1.3});  // shoulder: arm down is -z, forward is -y
  set(18, {-0.4, -2.7, -0.3}, {0.4, 0.0, 0.3});  // elbow: flexion is -y
  set(20, {-1.2, -0.6, -1.0}, {1.2, 0.6, 1.0});  // wrist
  set(22, {-0.3, -0.3, -1.2}, {0.3, 0.3, 0.6});  // hand
  for (int k = 0; k < kNumJoints; ++k) {
    const int m = kMirrorJoint[static_cast<std::size_t>(k)];
    if (m < k) {  // right joint: mirror image of the left one
      const Limit& src = l[static_cast<std::size_t>(m)];
      l[static_cast<std::size_t>(k)] = {{src.lo.x(), -src.hi.y(), -src.hi.z()},
                                        {src.hi.x(), -src.lo.y(), -src.lo.z()}};
    }
  }
  return l;
}
const std::array<Limit, kNumJoints> kLimits = leftLimits();

}  // namespace

const std::array<JointLimit, kNumJoints>& jointLimits() {
  return kLimits;
}

void applyJointLimits(BodyParams& params) {
  for (int k = 1; k < kNumJoints; ++k) {
    const Limit& l = kLimits[static_cast<std::size_t>(k)];
    for (int c = 0; c < 3; ++c) params.pose(k, c) = std::clamp(params.pose(k, c), l.lo[c], l.hi[c]);
  }
}

}  // namespace hmr

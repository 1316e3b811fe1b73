#pragma once
// Per-joint limits on the axis-angle components of local rotations (radians, SMPL local frames);
// the root is unlimited. Shared by the pose sampler and the fitting's limit term.
#include <Eigen/Core>
#include <array>

#include "hmr/body/body_model.h"

namespace hmr {

struct JointLimit {
  Eigen::Vector3d lo, hi;
};
const std::array<JointLimit, kNumJoints>& jointLimits();

// Clamps local rotations to the joint limits.
void applyJointLimits(BodyParams& params);

}  // namespace hmr

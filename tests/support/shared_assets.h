#pragma once
// The project's real assets for integration tests, loaded once per test program: the built
// OpenBody model, the shipped pose prior and the shared motion clips (HMR_TEST_* from CMake).
// The model and the prior ship in resources/; the motion clips live beside the checkout
// (shared_dirs.h).
#include <string>

#include "hmr/body/model_npz.h"
#include "hmr/sim/pose_sampler.h"
#include "hmr/solve/pose_prior.h"
#include "shared_dirs.h"

namespace hmr::test {

inline const BodyModel& openBody() {
  static const BodyModel m = loadBodyModel(HMR_TEST_MODEL);
  return m;
}
inline const PosePrior& shippedPosePrior() {
  static const PosePrior p = PosePrior::load(std::string(HMR_TEST_RESOURCES) + "/pose_prior.npz");
  return p;
}
inline const MotionLibrary& sharedMotions() {
  static const MotionLibrary lib = MotionLibrary::load(sharedMotionsDir(), openBody());
  return lib;
}

}  // namespace hmr::test

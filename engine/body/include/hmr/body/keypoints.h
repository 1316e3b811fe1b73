#pragma once
// 3D keypoints of a person in SMPL joint order, with per-joint weights (0: not given). The
// fit consumes them; dataset layouts and the keypoints file produce them.
#include <array>
#include <nlohmann/json_fwd.hpp>
#include <optional>
#include <string>
#include <string_view>

#include "hmr/body/body_model.h"

namespace hmr {

struct KeypointSet {
  JointPositions positions = JointPositions::Zero();
  std::array<double, kNumJoints> weight{};  // 0: not given
  int count() const;
  // JSON: {"joints": [[x, y, z] or null, ... 24 entries], "weights": [...] optional} or
  // {"joints": {"pelvis": [x, y, z], ...}} with SMPL joint names (kSmplJointNames).
  static KeypointSet fromJson(const nlohmann::json& json, const std::string& what);
};

// The SMPL joint index of `name` (kSmplJointNames), or nullopt.
std::optional<int> smplJointIndex(std::string_view name);

}  // namespace hmr

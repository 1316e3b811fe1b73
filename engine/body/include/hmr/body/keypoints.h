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

// Joint positions as JSON: [[x, y, z] x 24] (SMPL order). Reading throws InputError naming
// `what` unless there are 24 finite triples.
nlohmann::json jointsToJson(const JointPositions& joints);
JointPositions jointsFromJson(const nlohmann::json& json, const std::string& what);

// The SMPL joint index of `name` (kSmplJointNames), or nullopt.
std::optional<int> smplJointIndex(std::string_view name);

// One keypoint, [x, y, z] of finite numbers (the keypoints file, dataset layouts). Throws
// InputError "<what> must be [x, y, z]" or "<what> holds a non-finite or non-numeric
// coordinate"; `what` names the point ("file: joint 3", "file: person 2: keypoint 'nose'").
Eigen::Vector3d keypointFromJson(const nlohmann::json& value, const std::string& what);

}  // namespace hmr

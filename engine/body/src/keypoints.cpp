#include "hmr/body/keypoints.h"

#include <fmt/format.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "hmr/core/error.h"
#include "hmr/io/json_file.h"

namespace hmr {

std::optional<int> smplJointIndex(std::string_view name) {
  for (int k = 0; k < kNumJoints; ++k) {
    if (name == kSmplJointNames[static_cast<std::size_t>(k)]) return k;
  }
  return std::nullopt;
}

nlohmann::json jointsToJson(const JointPositions& joints) {
  nlohmann::json out = nlohmann::json::array();
  for (int q = 0; q < kNumJoints; ++q) out.push_back({joints(q, 0), joints(q, 1), joints(q, 2)});
  return out;
}

JointPositions jointsFromJson(const nlohmann::json& json, const std::string& what) {
  JointPositions joints;
  if (!json.is_array() || json.size() != kNumJoints)
    throw InputError(what + ": 'joints' must hold 24 [x, y, z]");
  for (int a = 0; a < kNumJoints; ++a) {
    joints.row(a) =
        keypointFromJson(json[static_cast<std::size_t>(a)], fmt::format("{}: joint {}", what, a))
            .transpose();
  }
  return joints;
}

Eigen::Vector3d keypointFromJson(const nlohmann::json& value, const std::string& what) {
  if (!value.is_array() || value.size() != 3) throw InputError(what + " must be [x, y, z]");
  Eigen::Vector3d p;
  for (int c = 0; c < 3; ++c) {
    const auto& v = value[static_cast<std::size_t>(c)];
    if (!v.is_number() || !std::isfinite(v.get<double>()))
      throw InputError(what + " holds a non-finite or non-numeric coordinate");
    p[c] = v.get<double>();
  }
  return p;
}

int KeypointSet::count() const {
  int n = 0;
  for (const double w : weight) n += w > 0 ? 1 : 0;
  return n;
}

KeypointSet KeypointSet::fromJson(const nlohmann::json& json, const std::string& what) {
  KeypointSet kp;
  withJsonErrors(what, [&] {
    if (!json.is_object() || !json.contains("joints"))
      throw InputError(what + ": expected an object with \"joints\"");
    const auto& joints = json.at("joints");
    auto readPoint = [&](const nlohmann::json& v, int k) {
      if (v.is_null()) return;
      kp.positions.row(k) = keypointFromJson(v, fmt::format("{}: joint {}", what, k)).transpose();
      kp.weight[static_cast<std::size_t>(k)] = 1.0;
    };
    if (joints.is_array()) {
      if (joints.size() != kNumJoints) {
        throw InputError(fmt::format(
            "{}: \"joints\" has {} entries, expected 24 (SMPL order; null for missing ones)", what,
            joints.size()));
      }
      for (int k = 0; k < kNumJoints; ++k) readPoint(joints[static_cast<std::size_t>(k)], k);
    } else if (joints.is_object()) {
      for (const auto& [name, v] : joints.items()) {
        const std::optional<int> found = smplJointIndex(name);
        if (!found)
          throw InputError(fmt::format(
              "{}: unknown joint name '{}' (use SMPL names: pelvis, left_hip, ...)", what, name));
        readPoint(v, *found);
      }
    } else {
      throw InputError(what + ": \"joints\" must be an array of 24 or an object by joint name");
    }
    if (json.contains("weights")) {
      const auto& w = json.at("weights");
      if (!w.is_array() || w.size() != kNumJoints)
        throw InputError(what + ": \"weights\" must hold 24 numbers");
      for (int k = 0; k < kNumJoints; ++k) {
        const double v = w[static_cast<std::size_t>(k)].get<double>();
        if (!(v >= 0) || !std::isfinite(v))
          throw InputError(fmt::format("{}: weight {} must be finite and >= 0", what, k));
        if (kp.weight[static_cast<std::size_t>(k)] > 0) kp.weight[static_cast<std::size_t>(k)] = v;
      }
    }
  });
  return kp;
}

}  // namespace hmr

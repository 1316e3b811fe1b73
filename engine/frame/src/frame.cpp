#include "hmr/frame/frame.h"

#include <cmath>
#include <nlohmann/json.hpp>

#include "hmr/core/error.h"
#include "hmr/io/json_file.h"

namespace hmr {

bool Box3::contains(const Eigen::Vector3d& p, double margin) const {
  const Eigen::Vector3d d = p - center;
  const double c = std::cos(yaw), s = std::sin(yaw);
  const Eigen::Vector3d local(c * d.x() + s * d.y(), -s * d.x() + c * d.y(), d.z());
  return (local.cwiseAbs().array() <= (0.5 * size.array() + margin)).all();
}

nlohmann::json boxToJson(const Box3& box) {
  return {{"center", {box.center.x(), box.center.y(), box.center.z()}},
          {"size", {box.size.x(), box.size.y(), box.size.z()}},
          {"yaw", box.yaw}};
}

Box3 boxFromJson(const nlohmann::json& json, const std::string& what) {
  Box3 b;
  withJsonErrors(what + ": box (center [3], size [3], yaw)", [&] {
    const auto& center = json.at("center");
    const auto& size = json.at("size");
    if (!center.is_array() || center.size() != 3 || !size.is_array() || size.size() != 3)
      throw InputError(what + ": box 'center' and 'size' must each hold 3 numbers");
    for (int k = 0; k < 3; ++k) {
      b.center[k] = center.at(static_cast<std::size_t>(k)).get<double>();
      b.size[k] = size.at(static_cast<std::size_t>(k)).get<double>();
    }
    b.yaw = json.value("yaw", 0.0);
  });
  if (!b.center.allFinite() || !b.size.allFinite() || !(b.size.array() >= 0).all() ||
      !std::isfinite(b.yaw))
    throw InputError(what + ": box centre/size/yaw must be finite, sizes >= 0");
  return b;
}

}  // namespace hmr

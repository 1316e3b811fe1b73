#include "hmr/frame/frame.h"

#include <cmath>

namespace hmr {

bool Box3::contains(const Eigen::Vector3d& p, double margin) const {
  const Eigen::Vector3d d = p - center;
  const double c = std::cos(yaw), s = std::sin(yaw);
  const Eigen::Vector3d local(c * d.x() + s * d.y(), -s * d.x() + c * d.y(), d.z());
  return (local.cwiseAbs().array() <= (0.5 * size.array() + margin)).all();
}

}  // namespace hmr

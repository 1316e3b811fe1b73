#include "hmr/body/rotation.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

namespace hmr {

Eigen::Matrix3d axisAngleToMatrix(const Eigen::Vector3d& axis_angle) {
  const double angle = axis_angle.norm();
  if (angle < 1e-12) {
    Eigen::Matrix3d k;
    k << 0, -axis_angle.z(), axis_angle.y(), axis_angle.z(), 0, -axis_angle.x(), -axis_angle.y(),
        axis_angle.x(), 0;
    return Eigen::Matrix3d::Identity() + k;
  }
  return Eigen::AngleAxisd(angle, axis_angle / angle).toRotationMatrix();
}

Eigen::Vector3d matrixToAxisAngle(const Eigen::Matrix3d& rotation) {
  const Eigen::AngleAxisd aa(rotation);  // via quaternion: stable over the whole range
  return aa.angle() * aa.axis();
}

double rotationAngleBetween(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  const double c = std::clamp(((a.transpose() * b).trace() - 1.0) / 2.0, -1.0, 1.0);
  return std::acos(c);
}

Eigen::Matrix3d rotationBetween(const Eigen::Vector3d& from, const Eigen::Vector3d& to) {
  return Eigen::Quaterniond::FromTwoVectors(from, to).toRotationMatrix();
}

Eigen::Matrix3d worldFromModelRotation(double heading) {
  // Model (x left, y up, z forward) -> world with the body facing +x: forward -> +x, up -> +z,
  // left -> +y; then the heading about z.
  Eigen::Matrix3d facing_x;
  facing_x << 0, 0, 1, 1, 0, 0, 0, 1, 0;
  return Eigen::AngleAxisd(heading, Eigen::Vector3d::UnitZ()).toRotationMatrix() * facing_x;
}

}  // namespace hmr

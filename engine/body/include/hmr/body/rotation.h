#pragma once
// Rotations as axis-angle vectors (direction = axis, norm = angle in radians), as SMPL stores
// its pose, and as 3x3 matrices.
#include <Eigen/Core>

namespace hmr {

// Rodrigues' formula R = I + sin(t) K + (1 - cos(t)) K^2, exact at t = 0.
Eigen::Matrix3d axisAngleToMatrix(const Eigen::Vector3d& axis_angle);
// Inverse of axisAngleToMatrix, angle in [0, pi]; stable near 0 and pi.
Eigen::Vector3d matrixToAxisAngle(const Eigen::Matrix3d& rotation);
// Angle (radians) of the rotation a^T b.
double rotationAngleBetween(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b);
// The smallest rotation that turns unit direction `from` into unit direction `to`.
Eigen::Matrix3d rotationBetween(const Eigen::Vector3d& from, const Eigen::Vector3d& to);
// Model (x left, y up, z forward) to a z-up world in which the body stands upright facing
// +x, turned by `heading` (radians) about z.
Eigen::Matrix3d worldFromModelRotation(double heading);

}  // namespace hmr

#pragma once
/// @file
/// Orientations typed by people: a rotation vector (axis times angle, rad), to and from the wire's
/// unit quaternion. A change of notation only, like N to N or rad to deg.

#include <array>

#include "grasp/v1/types.pb.h"

namespace grasp::client {

/// The unit quaternion of the rotation by |r| rad about r / |r| (identity for r = 0).
v1::Quaternion QuaternionFromRotationVector(double rx, double ry, double rz);

/// The rotation vector (rad) of a quaternion (normalised first; an all-zero one is the identity),
/// with angle in [0, pi].
std::array<double, 3> RotationVectorFromQuaternion(const v1::Quaternion& q);

}  // namespace grasp::client

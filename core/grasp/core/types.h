#pragma once
/// @file
/// Fixed-size Eigen types and counts shared by the whole core. Units are SI throughout (m, N, N m,
/// rad). Frames follow Drake's monogram notation: p_OC is point C measured and expressed in frame
/// O, X_OP is the pose of frame P in frame O.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <string_view>

namespace grasp::core {

/// The three digits of the tripod grasp, in the order used by every stacked vector and matrix
/// (paper eq. 1 and Table 2): thumb, index, middle.
enum class Finger { kThumb = 0, kIndex = 1, kMiddle = 2 };

inline constexpr int kNumFingers = 3;
inline constexpr int kJointsPerFinger = 4;
inline constexpr int kNumJoints = kNumFingers * kJointsPerFinger;  // 12
inline constexpr int kNumForceComponents = 3 * kNumFingers;        // 9 (hard-finger contacts)
inline constexpr int kNumInternalForceDofs = 3;  // dim ker G for three hard fingers

inline constexpr std::array<Finger, kNumFingers> kAllFingers = {Finger::kThumb, Finger::kIndex,
                                                                Finger::kMiddle};

/// Lower-case English name ("thumb", "index", "middle").
std::string_view FingerName(Finger finger);

inline int FingerIndex(Finger finger) { return static_cast<int>(finger); }

using Vector2 = Eigen::Vector2d;
using Vector3 = Eigen::Vector3d;
using Vector4 = Eigen::Vector4d;
using Matrix3 = Eigen::Matrix3d;
using RigidTransform = Eigen::Isometry3d;

/// Stacked contact forces t = [F_thumb; F_index; F_middle] (9), N, expressed in the object frame O.
/// Each F is the force the finger applies to the object.
using ContactForces = Eigen::Matrix<double, kNumForceComponents, 1>;
/// Joint torques tau = J^T t (12), N m, thumb joints 1..4, index 1..4, middle 1..4.
using JointTorques = Eigen::Matrix<double, kNumJoints, 1>;
/// Joint angles q (12), rad, in the same order as JointTorques.
using JointAngles = Eigen::Matrix<double, kNumJoints, 1>;
/// Diagonal of the weight matrix K (12), in the same order as JointTorques.
using JointWeights = Eigen::Matrix<double, kNumJoints, 1>;
/// A wrench [force (N); torque about O's origin (N m)], expressed in O.
using Wrench = Eigen::Matrix<double, 6, 1>;
/// Grasp matrix G (6x9), paper eq. 4.
using GraspMatrix = Eigen::Matrix<double, 6, kNumForceComponents>;
/// Orthonormal basis E of ker G (9x3).
using InternalForceBasis = Eigen::Matrix<double, kNumForceComponents, kNumInternalForceDofs>;
/// Hand Jacobian J (9x12): contact-point velocities (m/s) per joint rate (rad/s); block diagonal.
using HandJacobian = Eigen::Matrix<double, kNumForceComponents, kNumJoints>;
/// The internal-force coordinates y (3), N.
using InternalForceCoordinates = Eigen::Vector3d;

/// The force of one finger (3) out of the stacked vector.
inline Vector3 FingerForce(const ContactForces& t, Finger finger) {
  return t.segment<3>(3 * FingerIndex(finger));
}

}  // namespace grasp::core

#pragma once
/// @file
/// The kinematic model of one finger: a fixed DH row that places the first joint relative to the
/// palm, then four revolute joints (paper Table 1), with joint limits.

#include <array>
#include <string>

#include "grasp/core/grasp_error.h"
#include "grasp/core/hand/dh_row.h"
#include "grasp/core/types.h"

namespace grasp::core {

/// Range of one joint, rad, lower <= upper.
struct JointLimit {
  double lower_rad{-3.141592653589793};
  double upper_rad{3.141592653589793};
  bool Contains(double q_rad) const { return q_rad >= lower_rad && q_rad <= upper_rad; }
};

/// One finger. The chain starts at its base frame B, placed in the palm frame P by X_PB (identity
/// for the paper's hand, whose fixed first rows are all written in the palm frame), continues with
/// `fixed_row`, then `joint_rows[0..3]` (joints 1..4); the fingertip T is the origin of the last
/// frame.
struct FingerModel {
  RigidTransform X_PB{RigidTransform::Identity()};
  DhRow fixed_row;
  std::array<DhRow, kJointsPerFinger> joint_rows;
  std::array<JointLimit, kJointsPerFinger> limits;
};

/// Checks finiteness of every number and lower <= upper for every limit. Appends every violation
/// to `out`, named `field_prefix` + ".fixed_row", ".joint_rows[j]", ".limits[j]" or ".base_pose".
void CheckFingerModel(const FingerModel& finger, const std::string& field_prefix,
                      RuleViolations* out);

/// CheckFingerModel, then @throws GraspError with every violation.
void ValidateFingerModel(const FingerModel& finger, const std::string& field_prefix);

/// The frames of one finger at one posture, expressed in the object frame O.
struct FingerKinematics {
  /// Origin of joint j's axis (the frame before joint row j), m, in O.
  std::array<Vector3, kJointsPerFinger> p_OJ;
  /// Unit axis of joint j (z of the frame before joint row j), in O.
  std::array<Vector3, kJointsPerFinger> axis_O;
  /// Pose of the fingertip frame T in O.
  RigidTransform X_OT{RigidTransform::Identity()};
};

/// Forward kinematics of `finger` with the palm at X_OP and joint angles q (4, rad).
FingerKinematics ComputeFingerKinematics(const FingerModel& finger, const RigidTransform& X_OP,
                                         const Vector4& q);

/// Geometric (translational) Jacobian (3x4) of a point C rigidly attached to the distal phalanx:
/// column j = axis_j x (p_OC - p_OJ_j), m/rad. With C at the fingertip this is d p_OT / d q.
Eigen::Matrix<double, 3, kJointsPerFinger> ComputeFingerJacobian(const FingerKinematics& kinematics,
                                                                 const Vector3& p_OC);

}  // namespace grasp::core

#pragma once
/// @file
/// The hand: three fingers sharing a palm frame P, its posture, and the hand Jacobian (paper 2.5).

#include <array>

#include "grasp/core/grasp_error.h"
#include "grasp/core/hand/finger_model.h"
#include "grasp/core/statics/contact.h"
#include "grasp/core/types.h"

namespace grasp::core {

/// The three fingers (thumb, index, middle) and the coupling used to pose index and middle.
struct HandModel {
  std::array<FingerModel, kNumFingers> fingers;
  /// theta_DIP = ratio * theta_PIP for index and middle during inverse kinematics (paper 4.1: 2/3).
  double dip_pip_ratio{2.0 / 3.0};

  const FingerModel& finger(Finger f) const { return fingers[FingerIndex(f)]; }
};

/// Appends every violation of the hand's fingers (CheckFingerModel, named "hand.fingers[i]...")
/// and of "hand.dip_pip_ratio" (finite, >= 0) to `out`.
void CheckHandModel(const HandModel& hand, RuleViolations* out);

/// CheckHandModel, then @throws GraspError with every violation.
void ValidateHandModel(const HandModel& hand);

/// Where the palm is and how the joints are set.
struct HandPosture {
  /// X_OP: pose of the palm frame P in the object frame O.
  RigidTransform X_OP{RigidTransform::Identity()};
  /// Joint angles (12), rad: thumb 1..4, index 1..4, middle 1..4.
  JointAngles q{JointAngles::Zero()};

  Vector4 finger_q(Finger f) const { return q.segment<kJointsPerFinger>(4 * FingerIndex(f)); }
};

/// Forward kinematics of the three fingers.
std::array<FingerKinematics, kNumFingers> ComputeHandKinematics(const HandModel& hand,
                                                                const HandPosture& posture);

/// The three fingertip positions p_OT (m, in O).
std::array<Vector3, kNumFingers> ComputeFingertipPositions(const HandModel& hand,
                                                           const HandPosture& posture);

/// Where a finger is: the origins of its joints 1..4 (p_OJ, joint 1 at the finger's base in the
/// palm) and then its fingertip p_OT, m, in O; 5 points from base to tip, the segments of a
/// drawing.
using FingerJointPositions = std::array<Vector3, kJointsPerFinger + 1>;

/// Every finger's joint positions at `posture` (forward kinematics), thumb, index, middle.
std::array<FingerJointPositions, kNumFingers> ComputeJointPositions(const HandModel& hand,
                                                                    const HandPosture& posture);

/// The same from forward kinematics already computed (ComputeHandKinematics).
/// @param kinematics the three fingers' kinematics, thumb, index, middle.
std::array<FingerJointPositions, kNumFingers> JointPositionsOf(
    const std::array<FingerKinematics, kNumFingers>& kinematics);

/// The hand Jacobian J (9x12), block diagonal: block (f, f) is the Jacobian of contact point f,
/// taken as rigidly attached to finger f's distal phalanx. tau = J^T t gives the joint torques that
/// produce contact forces t.
HandJacobian ComputeHandJacobian(const HandModel& hand, const HandPosture& posture,
                                 const TripodContacts& contacts);

/// The same from forward kinematics already computed (ComputeHandKinematics).
/// @param kinematics the three fingers' kinematics, thumb, index, middle.
/// @param contacts the three contacts; only their points p_OC (m, in O) are used.
HandJacobian HandJacobianOf(const std::array<FingerKinematics, kNumFingers>& kinematics,
                            const TripodContacts& contacts);

}  // namespace grasp::core

#pragma once
/// @file
/// The closed-form inverse kinematics of one finger, which SolveFingerInverseKinematics tries
/// before its damped least squares (InverseKinematicsOptions::closed_form). The thumb (joint 4
/// fixed) is solved in closed form: its first two axes intersect, so the distance from their common
/// point to the contact fixes joint 3 (elbow up or down), the contact's height along joint 1's axis
/// then fixes joint 2 (two solutions) and its azimuth joint 1. Index and middle (joint 4 = r *
/// joint 3) are solved by a one-dimensional root: joints 2..4 are parallel (and not parallel to
/// joint 1), so the contact's height along joint 1's axis and its distance from it fix joint 1 (two
/// branches) and the planar point the chain must reach; the distance to that point is an equation
/// in joint 3 alone, whose roots on the joint's range are isolated with certified bounds and
/// refined by Newton's method; joint 2 then follows.
///
/// The closed form returns a posture only when it is the ONLY one within the joint limits (the
/// candidates of every branch and every 2 pi turn are counted, with margins), so that it is the
/// posture damped least squares converges to from any start, and only where the Jacobian is well
/// enough conditioned that damped least squares, which stops within its tolerance, lands within
/// 5e-10 rad of it. Otherwise it answers "no posture" and the caller runs damped least squares,
/// which also reports unreachable contacts (finger and miss distance).

#include <optional>

#include "grasp/core/hand/hand_model.h"
#include "grasp/core/types.h"

namespace grasp::core {

/// Why the closed form did or did not return a posture.
enum class ClosedFormStatus {
  /// The only posture within the limits, fingertip within tolerance of the contact.
  kSolved,
  /// The finger's DH rows are not of the structure the closed form assumes (see
  /// SolveFingerInverseKinematicsClosedForm), or the limits, ratio or thumb IP angle are invalid.
  kNotApplicable,
  /// No posture within the limits reaches the contact (not even within a margin).
  kNoSolution,
  /// Two or more postures within the limits (or within a margin of them), a continuum of them
  /// (contact on a joint axis), or a root that cannot be isolated with certainty.
  kSeveralSolutions,
  /// The only candidate missed the contact by more than the tolerance after forward kinematics.
  kMissedTolerance,
  /// The only posture within the limits, but so ill-conditioned (a bound on the smallest singular
  /// value of the 3 x 3 Jacobian of the free joints below 2e9 * tolerance_m, m/rad) that damped
  /// least squares, which stops within the tolerance, may end more than 5e-10 rad away from it.
  kIllConditioned,
};

/// The closed form's answer with its reason.
struct ClosedFormInverseKinematicsResult {
  ClosedFormStatus status{ClosedFormStatus::kNotApplicable};
  /// Joint angles (4, rad); set only when status is kSolved.
  Vector4 q{Vector4::Zero()};
};

/// SolveFingerInverseKinematicsClosedForm with the reason when there is no posture. Parameters as
/// there.
ClosedFormInverseKinematicsResult SolveFingerInverseKinematicsClosedFormWithStatus(
    const HandModel& hand, Finger finger, const RigidTransform& X_OP, const Vector3& p_OC,
    double thumb_ip_rad, double tolerance_m = 1e-12);

/// Joint angles (4, rad) of one finger that put its tip on p_OC with the palm at X_OP, inside the
/// finger's limits under the rule of SolveFingerInverseKinematics (thumb: joint 4 = thumb_ip_rad;
/// index and middle: joint 4 = hand.dip_pip_ratio * joint 3, joint 3 also bounded by joint 4's
/// limit), when that posture is the only one within the limits and well conditioned. Then it is
/// the posture SolveFingerInverseKinematics finds whenever that succeeds, to 5e-10 rad.
///
/// Applies when the thumb's joints 1 and 2 have intersecting axes (joint_rows[0].a_m = 0) that are
/// not parallel (|sin joint_rows[0].alpha_rad| >= 1e-3), and when the index and middle fingers'
/// joints 2, 3 and 4 are parallel (joint_rows[1] and [2] with alpha_rad = 0) and not parallel to
/// joint 1 (|sin joint_rows[0].alpha_rad| >= 1e-3). All other DH parameters, X_PB, the fixed row
/// and the joint limits are arbitrary.
///
/// @param hand the hand; fingers of another structure give std::nullopt.
/// @param finger which finger, and so which rule for joint 4.
/// @param X_OP pose of the palm frame P in the object frame O (rotation, translation m).
/// @param p_OC (3, m, in O) the contact the fingertip must reach.
/// @param thumb_ip_rad (rad) the thumb's joint 4; unused for index and middle.
/// @param tolerance_m (m) the largest accepted distance from the fingertip to p_OC, checked by
///   forward kinematics (ComputeFingerKinematics) as SolveFingerInverseKinematics checks it.
/// @return the posture (4, rad), or std::nullopt when the closed form does not apply, finds no
///   posture, finds several, misses the tolerance or is ill-conditioned: then
///   SolveFingerInverseKinematics runs its damped least squares.
std::optional<Vector4> SolveFingerInverseKinematicsClosedForm(const HandModel& hand, Finger finger,
                                                              const RigidTransform& X_OP,
                                                              const Vector3& p_OC,
                                                              double thumb_ip_rad,
                                                              double tolerance_m = 1e-12);

}  // namespace grasp::core

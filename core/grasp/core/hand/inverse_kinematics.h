#pragma once
/// @file
/// Inverse kinematics of the hand for a given palm pose (paper 4.1): the joint angles that put the
/// three fingertips on the three contact points. Index and middle use theta_DIP = r * theta_PIP
/// (r = HandModel::dip_pip_ratio); the thumb's IP angle is given and its other three joints solved.

#include <array>
#include <optional>

#include "grasp/core/grasp_error.h"
#include "grasp/core/hand/hand_model.h"
#include "grasp/core/types.h"

namespace grasp::core {

/// How far past the closest reach an unreachable contact's message suggests moving the palm, m.
inline constexpr double kUnreachableMarginM = 1e-3;

/// A fingertip that cannot reach its contact within the joint limits. The message names the
/// finger, the contact and the miss, and says where to move the palm: by the shift that puts the
/// closest fingertip found on the contact plus kUnreachableMarginM, in mm to 0.1 mm.
class UnreachableContactError : public GraspError {
 public:
  /// @param palm_shift_O (3, m, in O) the palm translation that puts the closest fingertip found
  ///   on the contact; unset when no posture satisfies the limits at all.
  /// @param p_OP (3, m, in O) where the palm is: the message also says where to put it.
  UnreachableContactError(Finger finger, double miss_distance_m, const Vector3& p_OC,
                          std::optional<Vector3> palm_shift_O = std::nullopt,
                          const Vector3& p_OP = Vector3::Zero());
  Finger finger() const { return finger_; }
  /// Distance (m) from the contact to the closest fingertip position found within the limits.
  double miss_distance_m() const { return miss_distance_m_; }
  /// The palm translation (m, in O) that would put the closest fingertip found on the contact, at
  /// the same joint angles; its norm is miss_distance_m. Also in the message, in mm.
  const std::optional<Vector3>& palm_shift_O() const { return palm_shift_O_; }

 private:
  Finger finger_;
  double miss_distance_m_;
  std::optional<Vector3> palm_shift_O_;
};

struct InverseKinematicsOptions {
  /// A fingertip closer than this to its contact (m) is on it.
  double tolerance_m{1e-12};
  /// Damped least-squares iterations per start. Near a solution the method converges in about 6
  /// iterations; a start that needs more is abandoned for the next one. On 2,000 jittered example
  /// layouts every cap from 15 to 200 found the same solutions (see docs/performance.md).
  int max_iterations{20};
  /// Try the closed form first (closed_form_inverse_kinematics.h): where it applies and finds the
  /// only posture within the limits, well conditioned, that posture is the one every start of the
  /// damped least squares converges to (to 5e-10 rad) and is returned at once, about ten times
  /// sooner; otherwise the damped least squares runs as without it.
  bool closed_form{true};
};

/// Joint angles (4, rad) of one finger that place its tip on p_OC with the palm at X_OP, inside the
/// finger's limits. `finger` selects the rule: thumb (joint 4 fixed at thumb_ip_rad) or index and
/// middle (joint 4 = hand.dip_pip_ratio * joint 3). Deterministic: the closed form first
/// (options.closed_form), then damped least squares from 27 starts on a grid over the joint ranges,
/// tried in order of their fingertip's distance to the contact, the first that converges returned.
/// @throws UnreachableContactError when no start reaches the contact within tolerance_m.
/// @throws GraspError naming "thumb_ip_angle" when that angle is outside the thumb's IP limit.
Vector4 SolveFingerInverseKinematics(const HandModel& hand, Finger finger,
                                     const RigidTransform& X_OP, const Vector3& p_OC,
                                     double thumb_ip_rad,
                                     const InverseKinematicsOptions& options = {});

/// The posture of the whole hand: SolveFingerInverseKinematics for each finger.
HandPosture SolveHandInverseKinematics(const HandModel& hand, const RigidTransform& X_OP,
                                       const TripodContacts& contacts, double thumb_ip_rad,
                                       const InverseKinematicsOptions& options = {});

}  // namespace grasp::core

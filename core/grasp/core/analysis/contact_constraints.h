#pragma once
/// @file
/// The contact constraints (paper 2.4): unilateral (eq. 7) and friction cone (eq. 8).

#include <optional>

#include "grasp/core/statics/contact.h"
#include "grasp/core/types.h"

namespace grasp::core {

/// A contact force of at most this magnitude is zero, N. Solvers leave residues of about 1e-12 of
/// the forces they balance (1e-10 N at 100 N), far below this; a millionth of a gram-force (1e-8 N)
/// is far below anything a finger or a force sensor resolves. A zero force does not push and has no
/// direction: its finger neither keeps the unilateral constraint nor lies in its friction cone, so
/// a grasp with a finger carrying no force is not stable (stability means every finger pushes
/// with more than this, inside its cone), and its friction angle margin is undefined.
inline constexpr double kNegligibleForceN = 1e-8;

/// How one contact force stands with respect to its contact's constraints.
struct ContactConstraintReport {
  /// f_n = n . F, N (> 0: the finger pushes); 0 for a zero force (|F| <= kNegligibleForceN).
  double normal_force_n{0.0};
  /// |F - f_n n|, N; 0 for a zero force.
  double tangential_force_n{0.0};
  /// mu f_n - |f_t|, N (>= 0 inside the friction cone); 0 for a zero force.
  double friction_margin_n{0.0};
  /// atan(mu) minus the angle between F and n, rad (>= 0 inside the cone; the stability measure of
  /// the virtual-finger scheme); atan(mu) - pi for a pure pull; unset for a zero force (no
  /// direction, |F| <= kNegligibleForceN).
  std::optional<double> friction_angle_margin_rad;
  /// f_n > 0 and the force is not zero (|F| > kNegligibleForceN).
  bool unilateral_holds{false};
  /// |f_t| <= mu f_n with the finger pushing.
  bool friction_holds{false};
  /// The torque about the normal M . n the finger applies, N m (0 for a hard finger).
  double normal_torque_nm{0.0};
  /// gamma f_n - |M|, N m (>= 0 within the torsional friction limit; 0 for a hard finger).
  double torsional_margin_nm{0.0};
  /// |M| <= gamma f_n (always true for a hard finger, which transmits no torque).
  bool torsional_holds{true};
};

/// Evaluates the constraints of `contact` for the force F_O (N, in O) and the torque about the
/// normal (N m; must be 0 for a hard finger) the finger applies. A force of magnitude at most
/// kNegligibleForceN counts as zero: no push, no cone, no margin (see kNegligibleForceN).
ContactConstraintReport EvaluateContactConstraints(const Contact& contact, const Vector3& F_O,
                                                   double normal_torque_nm = 0.0);

}  // namespace grasp::core

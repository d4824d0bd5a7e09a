#pragma once
/// @file
/// The contact constraints (paper 2.4): unilateral (eq. 7) and friction cone (eq. 8).

#include "grasp/core/contact.h"
#include "grasp/core/types.h"

namespace grasp {

/// How one contact force stands with respect to its contact's constraints.
struct ContactConstraintReport {
  /// f_n = n . F, N (> 0: the finger pushes).
  double normal_force_n{0.0};
  /// |F - f_n n|, N.
  double tangential_force_n{0.0};
  /// mu f_n - |f_t|, N (>= 0 inside the friction cone).
  double friction_margin_n{0.0};
  /// atan(mu) minus the angle between F and n, rad (>= 0 inside the cone; the stability measure of
  /// the virtual-finger scheme); atan(mu) - pi for a pure pull, undefined (0) for F = 0.
  double friction_angle_margin_rad{0.0};
  /// f_n > 0.
  bool unilateral_holds{false};
  /// |f_t| <= mu f_n.
  bool friction_holds{false};
  /// The torque about the normal M . n the finger applies, N m (0 for a hard finger).
  double normal_torque_nm{0.0};
  /// gamma f_n - |M|, N m (>= 0 within the torsional friction limit; 0 for a hard finger).
  double torsional_margin_nm{0.0};
  /// |M| <= gamma f_n (always true for a hard finger, which transmits no torque).
  bool torsional_holds{true};
};

/// Evaluates the constraints of `contact` for the force F_O (N, in O) and the torque about the
/// normal (N m; must be 0 for a hard finger) the finger applies.
ContactConstraintReport EvaluateContactConstraints(const Contact& contact, const Vector3& F_O,
                                                   double normal_torque_nm = 0.0);

}  // namespace grasp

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
};

/// Evaluates the constraints of `contact` for the force F_O (N, in O) the finger applies.
ContactConstraintReport EvaluateContactConstraints(const Contact& contact, const Vector3& F_O);

}  // namespace grasp

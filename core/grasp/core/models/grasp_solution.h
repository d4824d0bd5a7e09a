#pragma once
/// @file
/// Everything a minimum-torque prediction reports (issue: forces, their split, torques, cost, grip
/// force, force focus, constraint report, stability, solver status).

#include <array>
#include <string>

#include "grasp/core/analysis/contact_constraints.h"
#include "grasp/core/analysis/force_focus.h"
#include "grasp/core/models/min_torque.h"
#include "grasp/core/statics/contact.h"
#include "grasp/core/types.h"

namespace grasp::core {

struct GraspSolution {
  /// Internal-force coordinates y (3), N.
  InternalForceCoordinates y{InternalForceCoordinates::Zero()};
  /// Contact forces t = t_v + E y (9), N, in O.
  ContactForces forces{ContactForces::Zero()};
  /// Manipulating part t_v (9), N.
  ContactForces manipulating_forces{ContactForces::Zero()};
  /// Internal part E y (9), N.
  ContactForces internal_forces{ContactForces::Zero()};
  /// Joint torques J^T t (12), N m.
  JointTorques joint_torques{JointTorques::Zero()};
  /// ||K tau||, N m (K dimensionless).
  double cost{0.0};
  /// Perimeter of the internal-force triangle, N.
  double grip_force_n{0.0};
  ForceFocus focus;
  std::array<ContactConstraintReport, kNumFingers> constraints;
  /// Torques about the surface normals, N m (0 at hard-finger contacts).
  std::array<double, kNumFingers> normal_torques_nm{0.0, 0.0, 0.0};
  /// Every unilateral and friction constraint holds (and the torsional limit at soft fingers).
  bool stable{false};
  /// Always kConverged for the closed-form unconstrained solve.
  SolverStatus status{SolverStatus::kConverged};
  /// Objective evaluations (0 for the closed form).
  int evaluations{0};
  std::string solver_message;
};

/// Fills every derived quantity of a solution from y.
/// @throws GraspError when the layout is degenerate.
GraspSolution DescribeSolution(const TripodContacts& contacts, const MinTorqueProblem& problem,
                               const InternalForceCoordinates& y);

}  // namespace grasp::core

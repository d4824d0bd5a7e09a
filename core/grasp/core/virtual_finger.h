#pragma once
/// @file
/// The virtual-finger stability model (paper section 3, after Baud-Bovy & Soechting 2001): the
/// thumb force points at the virtual finger V, midway between the index and middle contacts; the
/// force focus F lies on the line from the thumb through V, where the grasp is most stable, that
/// is where the smallest friction angle margin of the three contact forces is largest; the grip
/// force is given. Unlike minimum torque it sees the orientations of the contact surfaces and
/// needs no hand model.

#include "grasp/core/contact.h"
#include "grasp/core/min_torque.h"
#include "grasp/core/solver_report.h"
#include "grasp/core/types.h"

namespace grasp {

struct VirtualFingerOptions {
  /// Samples of the focus position along the line for the global search, then a golden-section
  /// refinement around the best one.
  int samples{1200};
  /// The focus F = p_thumb + s (V - p_thumb) is searched over s in (0, s_max], V at s = 1 (where
  /// the thumb force would vanish, so excluded), beyond V for s > 1.
  double s_max{4.0};
};

struct VirtualFingerSolution {
  /// Internal-force coordinates y (3), N: the internal forces are E y.
  InternalForceCoordinates y{InternalForceCoordinates::Zero()};
  /// Where the focus lies on the line: F = p_thumb + s (V - p_thumb).
  double s{0.0};
  /// p_OF (m, in O).
  Vector3 p_OF{Vector3::Zero()};
  /// The smallest friction angle margin of the three total forces t_v + E y at the optimum, rad
  /// (>= 0: every force inside its cone and pushing).
  double min_margin_rad{0.0};
  /// Status kConverged (a dense sample of s and a golden-section refinement), margin evaluations.
  SolverReport report;
};

/// The internal forces (9, N, in O) whose in-plane lines meet at p_OF (projected onto the contact
/// plane), with the thumb's pointing from the thumb towards F, scaled to the grip force (the sum
/// of their magnitudes). Zero when no such forces exist (F on a contact, or on the line of two).
ContactForces InternalForcesWithFocus(const TripodContacts& contacts, const Vector3& p_OF, double grip_force_n);

/// The virtual-finger prediction for a problem (t_v and E; J and K are not used) at a grip force.
/// @throws GraspError when grip_force_n is not finite and > 0, or the options are out of range.
VirtualFingerSolution SolveVirtualFinger(const TripodContacts& contacts, const MinTorqueProblem& problem,
                                         double grip_force_n, const VirtualFingerOptions& options = {});

}  // namespace grasp

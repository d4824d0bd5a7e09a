#pragma once
/// @file
/// The virtual-finger stability model (paper section 3, after Baud-Bovy & Soechting 2001): the
/// thumb force points at the virtual finger V, midway between the index and middle contacts; the
/// force focus F lies on the line from the thumb through V, where the grasp is most stable, that
/// is where the smallest friction angle margin of the three contact forces is largest; the grip
/// force is given. Unlike minimum torque it sees the orientations of the contact surfaces and
/// needs no hand model.

#include <optional>

#include "grasp/core/models/min_torque.h"
#include "grasp/core/solvers/solver_report.h"
#include "grasp/core/statics/contact.h"
#include "grasp/core/types.h"

namespace grasp::core {

struct VirtualFingerOptions {
  /// Samples of the focus over the whole line (the global search), evenly spaced in the line angle
  /// u in (-pi/2, pi/2], F = p_thumb + tan(u) (V - p_thumb), u = pi/2 the point at infinity; then a
  /// golden-section refinement of u around the best sample.
  int samples{2400};
};

struct VirtualFingerSolution {
  /// Internal-force coordinates y (3), N: the internal forces are E y.
  InternalForceCoordinates y{InternalForceCoordinates::Zero()};
  /// The line angle of the focus, rad, in (-pi/2, pi/2]: s = tan(u); pi/2 when the forces are
  /// parallel.
  double u_rad{0.0};
  /// Where the focus lies on the line: F = p_thumb + s (V - p_thumb); s < 0 behind the thumb,
  /// s > 1 beyond V. Unset when the internal forces are parallel to the line (the focus at
  /// infinity).
  std::optional<double> s;
  /// p_OF (m, in O); unset with s.
  std::optional<Vector3> p_OF;
  /// The smallest friction angle margin of the three total forces t_v + E y at the optimum, rad
  /// (>= 0: every force inside its cone and pushing).
  double min_margin_rad{0.0};
  /// Status kConverged (a dense sample of s and a golden-section refinement), margin evaluations.
  SolverReport report;
};

/// The internal forces (9, N, in O) of the virtual-finger scheme with the focus at line angle u
/// (rad) of the line from the thumb through V: F = p_thumb + tan(u) (V - p_thumb), parallel to
/// the line for cos(u) = 0, pi-periodic in u. The thumb's force points from the thumb towards V
/// (the thumb presses towards the virtual finger, whichever side of it the focus lies), the index
/// and middle forces lie on the lines through F, and the three balance (force and moment); scaled
/// to the grip force (the sum of their magnitudes). Zero when F = V (s = 1: the thumb's force
/// would vanish).
ContactForces InternalForcesOnThumbLine(const TripodContacts& contacts, double u_rad,
                                        double grip_force_n);

/// The internal forces (9, N, in O) whose in-plane lines meet at p_OF (projected onto the contact
/// plane), with the thumb's pointing from the thumb towards F, scaled to the grip force (the sum
/// of their magnitudes). Zero when no such forces exist (F on a contact, or on the line of two).
ContactForces InternalForcesWithFocus(const TripodContacts& contacts, const Vector3& p_OF,
                                      double grip_force_n);

/// The virtual-finger prediction for a problem (t_v and E; J and K are not used) at a grip force:
/// the focus on the whole line, the point at infinity included, whose forces t_v + E y have the
/// largest smallest friction angle margin (every finger's force above kNegligibleForceN). Global to
/// the sampling: the best of `samples` even samples of u, refined by golden section to 1e-12 rad in
/// u within one sample spacing of it (tests compare with 100,000 samples of the whole line).
/// @throws GraspError when grip_force_n is not finite and > 0, or the options are out of range.
VirtualFingerSolution SolveVirtualFinger(const TripodContacts& contacts,
                                         const MinTorqueProblem& problem, double grip_force_n,
                                         const VirtualFingerOptions& options = {});

}  // namespace grasp::core

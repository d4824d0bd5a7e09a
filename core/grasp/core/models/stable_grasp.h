#pragma once
/// @file
/// Models that weigh effort against stability, which the paper's conclusion asks for ("more
/// realistic models of the human grasp should include both an energy expenditure and grasp
/// stability component"). Both work at a given grip force c, on the surface of internal forces
/// y = c d / grip(d) (d a direction), with the stability of a grasp measured as in the
/// virtual-finger scheme: the smallest friction angle margin s(y) = min_i [atan(mu_i) -
/// angle(F_i, n_i)] of the three total forces F = t_v + E y (s >= 0: every force pushes and lies in
/// its friction cone).
///
/// - Stable minimum torque: minimise C(y) = ||K tau|| subject to s(y) >= margin. When no y on the
///   surface reaches the margin it reports so and returns the most stable y (largest s).
/// - Torque-stability trade-off: minimise C(y) - lambda s(y), lambda in N m per rad; lambda = 0 is
///   minimum torque at the grip force, a large lambda approaches the most stable grasp.

#include <string>

#include "grasp/core/models/min_torque.h"
#include "grasp/core/solvers/solver_report.h"
#include "grasp/core/statics/contact.h"
#include "grasp/core/types.h"

namespace grasp::core {

struct StabilityOptions {
  /// The margin every force must keep inside its friction cone, rad, in [0, pi/2).
  double margin_rad{0.0};
  /// lambda of the trade-off, N m per rad of margin, >= 0.
  double weight_nm_per_rad{0.0};
  /// Directions sampled on a Fibonacci sphere before refining.
  int coarse_directions{1024};
  /// How many of the best mutually separated samples are refined (at least 0.3 rad apart).
  int refine_starts{4};
  /// Objective evaluations per refinement.
  int max_evaluations_per_start{800};
};

/// The rule is CheckStabilityOptions (input_rules.h).
/// @throws GraspError with every violation, named "stability.margin_rad",
/// "stability.weight_nm_per_rad" or "stability" (a search setting), when out of range.
void ValidateStabilityOptions(const StabilityOptions& options);

/// The smallest friction angle margin of the forces t (9, N) at the contacts, rad; a zero force
/// counts as -pi/2 (it neither pushes nor has a direction).
double SmallestFrictionAngleMargin(const TripodContacts& contacts, const ContactForces& t);

struct StableSolution {
  InternalForceCoordinates y{InternalForceCoordinates::Zero()};
  /// s(y), rad.
  double min_margin_rad{0.0};
  /// Status kConverged; kIterationLimit when a refinement ran out of evaluations; kInfeasible when
  /// no y at this grip force keeps the margin (y is then the most stable one found). Evaluations:
  /// cost and margin evaluations.
  SolverReport report;
};

/// Minimum torque at `grip_force_n` subject to every friction angle margin >= options.margin_rad.
/// @throws GraspError for a grip force that is not finite and > 0, or bad options.
StableSolution SolveStableMinTorque(const TripodContacts& contacts, const MinTorqueProblem& problem,
                                    double grip_force_n, const StabilityOptions& options = {});

/// Minimises C(y) - options.weight_nm_per_rad * s(y) at `grip_force_n`.
/// @throws GraspError for a grip force that is not finite and > 0, or bad options.
StableSolution SolveTorqueStabilityTradeoff(const TripodContacts& contacts,
                                            const MinTorqueProblem& problem, double grip_force_n,
                                            const StabilityOptions& options = {});

}  // namespace grasp::core

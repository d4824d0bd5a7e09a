#pragma once
/// @file
/// The minimum-torque model (paper 2.6): choose the internal-force coordinates y of
/// t = t_v + E y that minimise C(y) = ||K J^T t(y)||, either freely (eq. 11) or with the grip force
/// held at a given value (eq. 13). K may depend on the sign of each joint torque (the paper's
/// section 5: flexion and extension are produced by different muscles): C(y) = ||K(tau) tau||,
/// K(tau)_jj = k_j for tau_j >= 0 and k_negative_j for tau_j < 0. C^2 is then a convex, continuously
/// differentiable, piecewise quadratic function of y.

#include <array>
#include <string>

#include "grasp/core/contact.h"
#include "grasp/core/types.h"

namespace grasp {

/// Everything the cost depends on, for one grasp.
struct MinTorqueProblem {
  /// Manipulating forces t_v = -G^+ w_ext (9), N.
  ContactForces t_v{ContactForces::Zero()};
  /// Orthonormal basis of the internal forces (9x3).
  InternalForceBasis E{InternalForceBasis::Zero()};
  /// Hand Jacobian (9x12), m/rad.
  HandJacobian J{HandJacobian::Zero()};
  /// Diagonal of K (12): for every torque when `sign_dependent` is false, else for tau_j >= 0.
  JointWeights k{JointWeights::Ones()};
  /// Diagonal of K for tau_j < 0 (12); used only when `sign_dependent` is true.
  JointWeights k_negative{JointWeights::Ones()};
  /// Whether K depends on the sign of the torque.
  bool sign_dependent{false};
  /// Contact points (m, in O), for the squeezing convention.
  std::array<Vector3, kNumFingers> p_OC;
};

/// Builds the problem from the contacts, the hand Jacobian, the weights and the external wrench.
/// @throws GraspError when the contact layout is degenerate.
MinTorqueProblem MakeMinTorqueProblem(const TripodContacts& contacts, const HandJacobian& J,
                                      const JointWeights& k, const Wrench& w_ext);

/// The same with sign-dependent weights: `k` for positive torques, `k_negative` for negative ones.
MinTorqueProblem MakeMinTorqueProblem(const TripodContacts& contacts, const HandJacobian& J,
                                      const JointWeights& k, const JointWeights& k_negative,
                                      const Wrench& w_ext);

/// K(tau) tau (12): each torque times the weight for its sign, N m.
JointTorques WeightedTorques(const MinTorqueProblem& problem, const JointTorques& tau);

/// The cost C(y) = ||K(tau) J^T (t_v + E y)||, N m.
double MinTorqueCost(const MinTorqueProblem& problem, const InternalForceCoordinates& y);

/// The unconstrained minimiser y* = argmin ||A y + b||, A = K J^T E (12x3), b = K J^T t_v, by a
/// singular value decomposition. With w_ext = 0 it is y* = 0. With sign-dependent weights, Newton's
/// method on the piecewise quadratic C^2 with a backtracking line search from the solution for the
/// positive weights; it stops at the exact minimiser of a quadratic piece whose sign pattern it
/// stays on (where the gradient, continuous across pieces, is zero: the global minimum, C^2 being
/// convex).
/// @throws GraspError when A has rank below 3 (relative singular value below 1e-12): some internal
/// force then costs no torque and the minimum is not unique.
InternalForceCoordinates SolveMinTorqueUnconstrained(const MinTorqueProblem& problem);

/// Outcome of an iterative solve, reported rather than thrown.
enum class SolverStatus {
  kConverged,       ///< the local refinement met its tolerance
  kIterationLimit,  ///< the evaluation budget ran out first; the best point found is returned
  kFailure,         ///< the refinement failed or the result broke the grip-force constraint
  kInfeasible,      ///< no solution meets the model's constraints (stable_grasp.h); the closest is returned
};

std::string_view SolverStatusName(SolverStatus status);

/// Settings of the deterministic global search for the grip-force-constrained minimum.
struct GripForceSearchOptions {
  /// Directions of y sampled on a Fibonacci sphere before refining.
  int coarse_directions{256};
  /// How many of the best, mutually separated samples are refined.
  int refine_starts{4};
  /// Minimum angle between two refined starts, rad.
  double start_separation_rad{0.5};
  /// Objective evaluations allowed per refinement.
  int max_evaluations_per_start{400};
  /// Relative tolerance on the direction parameters for the refinement to stop.
  double xtol_rel{1e-12};
};

/// The result of the constrained solve.
struct GripForceSolution {
  InternalForceCoordinates y{InternalForceCoordinates::Zero()};
  SolverStatus status{SolverStatus::kFailure};
  /// Objective evaluations used (coarse search and refinements).
  int evaluations{0};
  /// |GripForce(E, y) - c|, N, as checked on the returned y.
  double grip_force_error_n{0.0};
  /// What happened, for humans.
  std::string message;
};

/// Minimises C(y) subject to GripForce(E, y) = c (c > 0). Every y of the form c d / g(d), d a
/// direction and g the grip force, satisfies the constraint exactly, so the search runs over
/// directions: a coarse Fibonacci-sphere sample, then L-BFGS (NLopt) from the best separated
/// samples, each on a local chart of the sphere. The returned y is checked against the constraint.
/// Convention: with w_ext = 0 and symmetric weights, C(y) = C(-y); of the two the squeezing one is
/// returned, the one with sum_i F_i . (centroid - p_OC_i) > 0 (fingers pushing towards the
/// contacts' centroid). With sign-dependent weights the two differ and the cheaper one is returned.
/// @throws GraspError naming "grip_force" unless c is finite and > 0.
GripForceSolution SolveMinTorqueAtGripForce(const MinTorqueProblem& problem, double grip_force_n,
                                            const GripForceSearchOptions& options = {});

}  // namespace grasp

#pragma once
/// @file
/// The minimum-torque model (paper 2.6): choose the internal-force coordinates y of
/// t = t_v + E y that minimise C(y) = ||K J^T t(y)||, either freely (eq. 11) or with the grip force
/// held at a given value (eq. 13). K may depend on the sign of each joint torque (the paper's
/// section 5: flexion and extension are produced by different muscles): C(y) = ||K(tau) tau||,
/// K(tau)_jj = k_j for tau_j >= 0 and k_negative_j for tau_j < 0. C^2 is then a convex,
/// continuously differentiable, piecewise quadratic function of y.

#include <array>
#include <string>

#include "grasp/core/solvers/grip_force_search.h"
#include "grasp/core/solvers/solver_report.h"
#include "grasp/core/statics/contact.h"
#include "grasp/core/types.h"

namespace grasp::core {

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

/// The rule of every minimum-torque solve, free or at a grip force: A = K J^T E has rank 3
/// (relative singular value above 1e-12), and so has it for the smaller of sign-dependent weights.
/// @throws GraspError (field "") otherwise: some internal force costs no torque (every one does
/// when the hand Jacobian is zero at the contacts) and the minimum is not unique.
void ValidateTorqueMapRank(const MinTorqueProblem& problem);

/// The problem on the grip-force surface (grip_force_search.h): z = y, B = J^T E, a = J^T t_v,
/// Phi = E, the weights and the contact points.
GripForceSurface MinTorqueSurface(const MinTorqueProblem& problem);

/// The result of the constrained solve.
struct GripForceSolution {
  InternalForceCoordinates y{InternalForceCoordinates::Zero()};
  SolverReport report;
  /// |GripForce(E, y) - c|, N, as checked on the returned y.
  double grip_force_error_n{0.0};
};

/// Minimises C(y) subject to GripForce(E, y) = c (c > 0) by the one search on the grip-force
/// surface (grip_force_search.h: samples, kink directions, Newton on charts of the sphere, the
/// constraint checked on the returned y). Convention: with w_ext = 0 and symmetric weights,
/// C(y) = C(-y); of the two the squeezing one is returned, the one with sum_i F_i . (centroid -
/// p_OC_i) > 0 (fingers pushing towards the contacts' centroid). With sign-dependent weights the
/// two differ and the cheaper one is returned. The overall scale of K does not change the answer.
/// @throws GraspError naming "grip_force" unless c is finite and > 0, and as
/// ValidateTorqueMapRank.
GripForceSolution SolveMinTorqueAtGripForce(const MinTorqueProblem& problem, double grip_force_n,
                                            const GripForceSearchOptions& options = {});

}  // namespace grasp::core

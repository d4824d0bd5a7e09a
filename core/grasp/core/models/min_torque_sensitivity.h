#pragma once
/// @file
/// How the minimum-torque solution moves with the weights: the derivative of the optimal internal
/// forces y* with respect to the log-weights theta_j = ln k_j, by the implicit function theorem on
/// the optimality conditions. A weight fit (weight_fit.h) uses it for Gauss-Newton steps and for
/// the standard errors of the fitted weights.
///
/// With tau = J^T (t_v + E y) = M y + c (M = J^T E, 12x3; c = J^T t_v) and D = K^2, the cost is
/// C(y) = tau' D tau, with gradient 2 M' D tau and Hessian 2 M' D M. At fixed y, the derivative of
/// the gradient with respect to theta_j is 4 k_j^2 tau_j m_j', m_j the j-th row of M.
/// - Free (eq. 11): 2 M' D tau = 0, so dy/dtheta_j = -(2 M' D M)^-1 4 k_j^2 tau_j m_j'.
/// - At a grip force (eq. 13), g(y) = sum_i |Q_i y| = f (Q_i the rows of E for finger i): with the
///   multiplier mu = -(grad C . grad g) / |grad g|^2 and the Hessian of the Lagrangian
///   H = 2 M' D M + mu sum_i (Q_i'Q_i - Q_i'u_i u_i'Q_i) / |Q_i y| (u_i = Q_i y / |Q_i y|), the
///   step stays on the surface: dy = T (T' H T)^-1 T' (-4 k_j^2 tau_j m_j'), T an orthonormal basis
///   of the plane orthogonal to grad g.
/// Scaling every weight by one factor moves nothing: the twelve columns sum to zero.

#include <optional>

#include "grasp/core/models/min_torque.h"
#include "grasp/core/types.h"

namespace grasp::core {

/// dy*/dtheta (3x12): column j is the derivative of the optimal internal-force coordinates with
/// respect to ln k_j, N per unit log-weight.
using InternalForceWeightJacobian = Eigen::Matrix<double, kNumInternalForceDofs, kNumJoints>;

/// The derivative of the minimum-torque solution y with respect to the log-weights.
/// @param problem the problem solved (one K for both torque signs: `sign_dependent` false).
/// @param y the solution (3): SolveMinTorqueUnconstrained's, or SolveMinTorqueAtGripForce's.
/// @param grip_force_n unset for the free solve; the grip force (N) the solution is held at.
/// @return nullopt where the derivative does not exist or is ill-determined: with a grip force,
///         where a finger's internal force vanishes (|Q_i y| <= 1e-9 x the grip force: the
///         surface has a kink there), or where the reduced Hessian T'HT is not positive definite
///         (condition above 1e12); free, where 2 M'DM is singular to that condition.
/// @throws GraspError when `problem` is sign-dependent.
std::optional<InternalForceWeightJacobian> MinTorqueWeightSensitivity(
    const MinTorqueProblem& problem, const InternalForceCoordinates& y,
    std::optional<double> grip_force_n);

}  // namespace grasp::core

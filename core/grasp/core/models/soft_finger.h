#pragma once
/// @file
/// Minimum torque with soft-finger contacts (paper 2.1): a soft finger i applies a force F_i and a
/// torque m_i n_i about its surface normal. Equilibrium is G t + N m = -w_ext, N the 6 x s matrix
/// with columns [0; n_i] for the s soft contacts, so
///   t = t_v + T m + E y,   T = -G^+ N (9 x s),
/// with y (3) the hard-finger internal-force coordinates and m (s) the normal torques, free. The
/// finger produces m_i n_i through its distal phalanx, which costs the joint torques W m, W_ji =
/// axis_j . n_i for the joints j of finger i (the transposed rotational Jacobian), so
///   tau = J^T t + W m,
/// and the model minimises ||K(tau) tau|| over z = (y, m), freely or at a grip force. The grip
/// force is the sum of the magnitudes of the internal forces E y + T m (the force part of the
/// extended grasp matrix's null space).

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "grasp/core/hand/hand_model.h"
#include "grasp/core/models/grasp_solution.h"
#include "grasp/core/models/min_torque.h"
#include "grasp/core/solvers/solver_report.h"
#include "grasp/core/statics/contact.h"

namespace grasp::core {

/// Whether any of the contacts is a soft finger.
bool HasSoftContacts(const TripodContacts& contacts);

struct SoftFingerProblem {
  /// t_v, E, J and the weights, as for hard fingers.
  MinTorqueProblem hard;
  /// The soft contacts' indices, ascending (1 to 3 of them).
  std::vector<int> soft;
  /// Forces per unit normal torque, T = -G^+ N (9 x s), N.
  Eigen::MatrixXd T;
  /// Joint torques per unit normal torque W (12 x s), N m per N m.
  Eigen::MatrixXd W;
  /// The contact points, for the squeezing convention.
  TripodContacts contacts;

  int dimension() const { return 3 + static_cast<int>(soft.size()); }
};

/// Builds the problem at a posture of `hand`; J is the hand Jacobian at that posture.
/// @throws GraspError when no contact is soft or the layout is degenerate.
SoftFingerProblem MakeSoftFingerProblem(const TripodContacts& contacts, const HandModel& hand,
                                        const HandPosture& posture, const HandJacobian& J,
                                        const JointWeights& k, const JointWeights& k_negative,
                                        const Wrench& w_ext);

/// The contact forces t(z) (9), N.
ContactForces SoftFingerForces(const SoftFingerProblem& problem, const Eigen::VectorXd& z);
/// The joint torques tau(z) (12), N m.
JointTorques SoftFingerJointTorques(const SoftFingerProblem& problem, const Eigen::VectorXd& z);
/// ||K(tau) tau||, N m.
double SoftFingerCost(const SoftFingerProblem& problem, const Eigen::VectorXd& z);
/// The sum of the magnitudes of the internal forces E y + T m, N.
double SoftFingerGripForce(const SoftFingerProblem& problem, const Eigen::VectorXd& z);

struct SoftFingerSolution {
  /// (y, m): 3 + s values (N, then N m).
  Eigen::VectorXd z;
  SolverReport report;
};

/// The minimum-torque z: least squares (Newton on the pieces for sign-dependent weights) when
/// `grip_force_n` is unset; at the grip force, the one search on the grip-force surface
/// (grip_force_search.h) in n = 3 + s unknowns, with the hard-finger solution (m = 0) as a hint:
/// its coordinates w = R z (Phi = [E T] = Q R) weigh a normal torque by the internal forces it
/// causes, so that the sample of directions covers forces and torques alike. With w_ext = 0 and
/// symmetric weights the squeezing one of z and -z is returned.
/// @throws GraspError when the weighted torque map has rank below 3 + s.
SoftFingerSolution SolveSoftFingerMinTorque(const SoftFingerProblem& problem,
                                            std::optional<double> grip_force_n,
                                            const GripForceSearchOptions& options = {});

/// Every derived quantity of a solution (forces, torques, cost, grip force, focus, the constraint
/// report with the torsional limit, the normal torques).
GraspSolution DescribeSoftFingerSolution(const SoftFingerProblem& problem,
                                         const Eigen::VectorXd& z);

}  // namespace grasp::core

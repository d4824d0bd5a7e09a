#include "grasp/core/models/min_torque.h"

#include <Eigen/QR>
#include <Eigen/SVD>
#include <cmath>

#include "grasp/core/grasp_error.h"
#include "grasp/core/solvers/piecewise_quadratic.h"
#include "grasp/core/statics/grasp_matrix.h"
#include "grasp/core/statics/grip_force.h"

namespace grasp::core {
namespace {

using Matrix12x3 = Eigen::Matrix<double, kNumJoints, 3>;

Matrix12x3 WeightedTorqueMap(const MinTorqueProblem& problem) {
  return problem.k.asDiagonal() * (problem.J.transpose() * problem.E);
}

JointTorques WeightedTorqueOffset(const MinTorqueProblem& problem) {
  return problem.k.asDiagonal() * (problem.J.transpose() * problem.t_v);
}

Matrix12x3 UnweightedTorqueMap(const MinTorqueProblem& problem) {
  return problem.J.transpose() * problem.E;
}

// The rank rule on the singular values s of a weighted torque map (descending): rank 3, the
// smallest above 1e-12 of the largest. `which` says which weights, for the message.
void CheckRank(const Vector3& s, const char* which) {
  if (!(s[2] > 1e-12 * s[0])) {
    throw GraspError(
        "", Describe("K J^T E has rank below 3", which, " (singular values ", s.transpose(),
                     "): an internal force costs no torque in this posture, so the "
                     "minimum-torque forces are not unique"));
  }
}

// The rule for the smaller of the sign-dependent weights (the first check being K's own).
void CheckLighterRank(const MinTorqueProblem& problem) {
  if (!problem.sign_dependent) return;
  const JointWeights lighter = problem.k.cwiseMin(problem.k_negative);
  CheckRank(Eigen::JacobiSVD<Matrix12x3>(lighter.asDiagonal() * UnweightedTorqueMap(problem))
                .singularValues(),
            " for the smaller of the sign-dependent weights");
}

// The sign-dependent minimum from y (piecewise_quadratic.h).
InternalForceCoordinates SolvePiecewiseUnconstrained(const MinTorqueProblem& problem,
                                                     const Vector3& y) {
  return MinimizePiecewiseQuadratic(UnweightedTorqueMap(problem),
                                    JointTorques(problem.J.transpose() * problem.t_v), problem.k,
                                    problem.k_negative, y);
}

}  // namespace

MinTorqueProblem MakeMinTorqueProblem(const TripodContacts& contacts, const HandJacobian& J,
                                      const JointWeights& k, const Wrench& w_ext) {
  MinTorqueProblem problem;
  problem.E = ComputeInternalForceBasis(contacts);
  problem.t_v = ComputeManipulatingForces(ComputeGraspMatrix(contacts), w_ext);
  problem.J = J;
  problem.k = k;
  problem.k_negative = k;
  for (int i = 0; i < kNumFingers; ++i) problem.p_OC[i] = contacts[i].p_OC;
  return problem;
}

MinTorqueProblem MakeMinTorqueProblem(const TripodContacts& contacts, const HandJacobian& J,
                                      const JointWeights& k, const JointWeights& k_negative,
                                      const Wrench& w_ext) {
  MinTorqueProblem problem = MakeMinTorqueProblem(contacts, J, k, w_ext);
  problem.k_negative = k_negative;
  problem.sign_dependent = k_negative != k;
  return problem;
}

JointTorques WeightedTorques(const MinTorqueProblem& problem, const JointTorques& tau) {
  if (!problem.sign_dependent) return problem.k.asDiagonal() * tau;
  JointTorques weighted;
  for (int j = 0; j < kNumJoints; ++j) {
    weighted[j] = (tau[j] >= 0.0 ? problem.k[j] : problem.k_negative[j]) * tau[j];
  }
  return weighted;
}

double MinTorqueCost(const MinTorqueProblem& problem, const InternalForceCoordinates& y) {
  return WeightedTorques(problem, problem.J.transpose() * (problem.t_v + problem.E * y)).norm();
}

InternalForceCoordinates SolveMinTorqueUnconstrained(const MinTorqueProblem& problem) {
  const Matrix12x3 A = WeightedTorqueMap(problem);
  const JointTorques b = WeightedTorqueOffset(problem);
  // A = Q R (Householder, Q with orthonormal columns): the least-squares y solves R y = -Q^T b,
  // and A's singular values are R's, from a 3x3 SVD (a 12x3 one forms its full 12x12 U). They
  // equal, to rounding (eps |A|), those ValidateTorqueMapRank takes from A itself.
  const Eigen::HouseholderQR<Matrix12x3> qr(A);
  const Eigen::Matrix3d R = qr.matrixQR().topRows<3>().triangularView<Eigen::Upper>();
  CheckRank(Eigen::JacobiSVD<Eigen::Matrix3d>(R).singularValues(), "");
  const Vector3 y = qr.solve(-b);
  if (!problem.sign_dependent) return y;
  CheckLighterRank(problem);
  return SolvePiecewiseUnconstrained(problem, y);
}

GripForceSurface MinTorqueSurface(const MinTorqueProblem& problem) {
  GripForceSurface surface;
  surface.B = UnweightedTorqueMap(problem);
  surface.a = problem.J.transpose() * problem.t_v;
  surface.Phi = problem.E;
  surface.k_positive = problem.k;
  surface.k_negative = problem.k_negative;
  surface.sign_dependent = problem.sign_dependent;
  surface.p_OC = problem.p_OC;
  return surface;
}

void ValidateTorqueMapRank(const MinTorqueProblem& problem) {
  CheckRank(Eigen::JacobiSVD<Matrix12x3>(WeightedTorqueMap(problem)).singularValues(), "");
  CheckLighterRank(problem);
}

GripForceSolution SolveMinTorqueAtGripForce(const MinTorqueProblem& problem, double grip_force_n,
                                            const GripForceSearchOptions& options) {
  // With a grip force as without one: on a rank-deficient map (a zero hand Jacobian at the
  // contacts, say) the search would return one of many equally cheap answers.
  ValidateTorqueMapRank(problem);
  const GripForceSearchResult found =
      SearchGripForceSurface(MinTorqueSurface(problem), grip_force_n, options);
  GripForceSolution solution;
  solution.y = found.z;
  solution.report = found.report;
  solution.grip_force_error_n = std::abs(GripForce(problem.E, solution.y) - grip_force_n);
  return solution;
}

}  // namespace grasp::core

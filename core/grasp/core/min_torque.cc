#include "grasp/core/min_torque.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <numeric>
#include <vector>

#include <Eigen/SVD>
#include <nlopt.h>

#include "grasp/core/grasp_error.h"
#include "grasp/core/grasp_matrix.h"
#include "grasp/core/grip_force.h"
#include "grasp/core/nlopt_status.h"
#include "grasp/core/sphere_sampling.h"
#include "grasp/core/piecewise_quadratic.h"

namespace grasp {
namespace {

using Matrix12x3 = Eigen::Matrix<double, kNumJoints, 3>;

// C(y)^2 = |A y + b|^2 = y^T Q y + 2 p^T y + r (symmetric weights), or with sign-dependent weights
// sum_j (k_j(tau_j) tau_j)^2, tau = a + B y; and the grip force through M_i = E_i^T E_i.
struct ReducedProblem {
  Matrix3 Q;
  Vector3 p;
  double r;
  bool piecewise = false;
  Matrix12x3 B;
  JointTorques a;
  JointWeights k_positive;
  JointWeights k_negative;
  std::array<Matrix3, kNumFingers> M;
  double c;
  long evaluations = 0;

  double Grip(const Vector3& d) const {
    double g = 0.0;
    for (const Matrix3& Mi : M) g += std::sqrt(std::max(0.0, d.dot(Mi * d)));
    return g;
  }
  // The point on the constraint surface in direction d.
  Vector3 OnSurface(const Vector3& d) const { return (c / Grip(d)) * d; }
  // C(y)^2 and, when asked, its gradient with respect to y.
  double CostSquared(const Vector3& y, Vector3* grad_y) const {
    if (!piecewise) {
      if (grad_y != nullptr) *grad_y = 2.0 * (Q * y + p);
      return y.dot(Q * y) + 2.0 * p.dot(y) + r;
    }
    const JointTorques tau = a + B * y;
    JointTorques w2tau;
    for (int j = 0; j < kNumJoints; ++j) {
      const double k = tau[j] >= 0.0 ? k_positive[j] : k_negative[j];
      w2tau[j] = k * k * tau[j];
    }
    if (grad_y != nullptr) *grad_y = 2.0 * (B.transpose() * w2tau);
    return tau.dot(w2tau);
  }
  // Cost squared at the surface point in direction d, and its gradient with respect to d.
  double Evaluate(const Vector3& d, Vector3* gradient) {
    ++evaluations;
    double g = 0.0;
    Vector3 grad_g = Vector3::Zero();
    for (const Matrix3& Mi : M) {
      const Vector3 Mid = Mi * d;
      const double ni = std::sqrt(std::max(0.0, d.dot(Mid)));
      g += ni;
      if (ni > 1e-300) grad_g += Mid / ni;
    }
    const Vector3 y = (c / g) * d;
    if (gradient == nullptr) return CostSquared(y, nullptr);
    Vector3 grad_y;
    const double value = CostSquared(y, &grad_y);
    *gradient = (c / g) * (grad_y - grad_g * (d.dot(grad_y) / g));
    return value;
  }
};

struct Chart {
  ReducedProblem* problem;
  Vector3 d0;
  Eigen::Matrix<double, 3, 2> U;
};

double ChartObjective(unsigned n, const double* u, double* grad, void* data) {
  (void)n;
  auto* chart = static_cast<Chart*>(data);
  const Vector3 d = chart->d0 + chart->U * Vector2(u[0], u[1]);
  Vector3 grad_d;
  const double value = chart->problem->Evaluate(d, grad != nullptr ? &grad_d : nullptr);
  if (grad != nullptr) {
    const Vector2 gu = chart->U.transpose() * grad_d;
    grad[0] = gu[0];
    grad[1] = gu[1];
  }
  return value;
}

struct Refinement {
  Vector3 d;
  double value;
  nlopt_result result;
};

Refinement Refine(ReducedProblem* problem, const Vector3& d0, const GripForceSearchOptions& options) {
  Chart chart{problem, d0.normalized(), TangentBasis(d0.normalized())};
  nlopt_opt opt = nlopt_create(NLOPT_LD_LBFGS, 2);
  nlopt_set_min_objective(opt, ChartObjective, &chart);
  nlopt_set_xtol_rel(opt, options.xtol_rel);
  nlopt_set_xtol_abs1(opt, options.xtol_rel);
  nlopt_set_ftol_rel(opt, 1e-15);
  nlopt_set_maxeval(opt, options.max_evaluations_per_start);
  double u[2] = {0.0, 0.0};
  double value = 0.0;
  const nlopt_result result = nlopt_optimize(opt, u, &value);
  nlopt_destroy(opt);
  const Vector3 d = chart.d0 + chart.U * Vector2(u[0], u[1]);
  // A failed run may leave value unset: evaluate the returned point itself.
  return {d, problem->Evaluate(d, nullptr), result};
}

Matrix12x3 WeightedTorqueMap(const MinTorqueProblem& problem) {
  return problem.k.asDiagonal() * (problem.J.transpose() * problem.E);
}

JointTorques WeightedTorqueOffset(const MinTorqueProblem& problem) {
  return problem.k.asDiagonal() * (problem.J.transpose() * problem.t_v);
}

Matrix12x3 UnweightedTorqueMap(const MinTorqueProblem& problem) {
  return problem.J.transpose() * problem.E;
}

// The sign-dependent minimum from y (piecewise_quadratic.h).
InternalForceCoordinates SolvePiecewiseUnconstrained(const MinTorqueProblem& problem, const Vector3& y) {
  return MinimizePiecewiseQuadratic(UnweightedTorqueMap(problem), JointTorques(problem.J.transpose() * problem.t_v),
                                    problem.k, problem.k_negative, y);
}

}  // namespace

std::string_view SolverStatusName(SolverStatus status) {
  switch (status) {
    case SolverStatus::kConverged:
      return "converged";
    case SolverStatus::kIterationLimit:
      return "iteration limit";
    case SolverStatus::kFailure:
      return "failure";
    case SolverStatus::kInfeasible:
      return "infeasible";
  }
  return "unknown";
}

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
  const Eigen::JacobiSVD<Matrix12x3> svd(A, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Vector3 s = svd.singularValues();
  if (!(s[2] > 1e-12 * s[0])) {
    throw GraspError("", Describe("K J^T E has rank below 3 (singular values ", s.transpose(),
                                  "): an internal force costs no torque in this posture, so the "
                                  "minimum-torque forces are not unique"));
  }
  const Vector3 y = svd.solve(-b);
  if (!problem.sign_dependent) return y;
  const JointWeights lighter = problem.k.cwiseMin(problem.k_negative);
  const Matrix12x3 B = UnweightedTorqueMap(problem);
  const Eigen::JacobiSVD<Matrix12x3> lighter_svd(lighter.asDiagonal() * B);
  const Vector3 sl = lighter_svd.singularValues();
  if (!(sl[2] > 1e-12 * sl[0])) {
    throw GraspError("", Describe("K J^T E has rank below 3 for the smaller of the sign-dependent "
                                  "weights (singular values ", sl.transpose(), ")"));
  }
  return SolvePiecewiseUnconstrained(problem, y);
}

GripForceSolution SolveMinTorqueAtGripForce(const MinTorqueProblem& problem, double grip_force_n,
                                            const GripForceSearchOptions& options) {
  if (!std::isfinite(grip_force_n) || grip_force_n <= 0.0) {
    throw GraspError("grip_force", Describe("must be finite and > 0 N, got ", grip_force_n));
  }
  const Matrix12x3 A = WeightedTorqueMap(problem);
  const JointTorques b = WeightedTorqueOffset(problem);
  ReducedProblem reduced;
  reduced.Q = A.transpose() * A;
  reduced.p = A.transpose() * b;
  reduced.r = b.squaredNorm();
  for (int i = 0; i < kNumFingers; ++i) {
    const Eigen::Matrix<double, 3, 3> Ei = problem.E.block<3, 3>(3 * i, 0);
    reduced.M[i] = Ei.transpose() * Ei;
  }
  reduced.c = grip_force_n;
  if (problem.sign_dependent) {
    reduced.piecewise = true;
    reduced.B = UnweightedTorqueMap(problem);
    reduced.a = problem.J.transpose() * problem.t_v;
    reduced.k_positive = problem.k;
    reduced.k_negative = problem.k_negative;
  }

  // Coarse search: a Fibonacci lattice of directions, plus the unconstrained optimum's direction.
  std::vector<Vector3> directions = FibonacciDirections(std::max(options.coarse_directions, 8));
  if (b.squaredNorm() > 0.0) {
    const Eigen::JacobiSVD<Matrix12x3> svd(A, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Vector3 y_free = svd.solve(-b);
    if (problem.sign_dependent) y_free = SolvePiecewiseUnconstrained(problem, y_free);
    if (y_free.norm() > 0.0) directions.push_back(y_free.normalized());
  }
  std::vector<double> values(directions.size());
  for (size_t i = 0; i < directions.size(); ++i) values[i] = reduced.Evaluate(directions[i], nullptr);
  std::vector<size_t> order(directions.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t c) { return values[a] < values[c]; });

  std::vector<Vector3> starts;
  const double min_cos = std::cos(options.start_separation_rad);
  for (size_t i : order) {
    if (static_cast<int>(starts.size()) >= std::max(options.refine_starts, 1)) break;
    const bool separated = std::all_of(starts.begin(), starts.end(), [&](const Vector3& s) {
      return s.dot(directions[i]) < min_cos;
    });
    if (separated) starts.push_back(directions[i]);
  }

  Refinement best{starts.front(), values[order.front()], NLOPT_FAILURE};
  bool have_refined = false;
  for (const Vector3& start : starts) {
    const Refinement refined = Refine(&reduced, start, options);
    if (!have_refined || refined.value < best.value) {
      best = refined;
      have_refined = true;
    }
  }

  GripForceSolution solution;
  Vector3 y = reduced.OnSurface(best.d);
  // Squeezing convention when the problem is symmetric (w_ext = 0: b = 0, so C(y) = C(-y)).
  if (b.squaredNorm() == 0.0 && !problem.sign_dependent) {
    const ContactForces t = problem.t_v + problem.E * y;
    const Vector3 centroid = (problem.p_OC[0] + problem.p_OC[1] + problem.p_OC[2]) / 3.0;
    double squeeze = 0.0;
    for (int i = 0; i < kNumFingers; ++i) squeeze += t.segment<3>(3 * i).dot(centroid - problem.p_OC[i]);
    if (squeeze < 0.0) y = -y;
  }
  solution.y = y;
  solution.evaluations = static_cast<int>(reduced.evaluations);
  solution.status = SolverStatusOf(best.result);
  solution.grip_force_error_n = std::abs(GripForce(problem.E, y) - grip_force_n);
  solution.message = Describe("NLopt L-BFGS result ", static_cast<int>(best.result), " after ",
                              starts.size(), " refinements of ", directions.size(),
                              " coarse directions");
  if (!(solution.grip_force_error_n <= 1e-9 * grip_force_n)) {
    solution.status = SolverStatus::kFailure;
    solution.message = Describe("grip force constraint violated by ", solution.grip_force_error_n,
                                " N (", solution.message, ")");
  }
  return solution;
}

}  // namespace grasp

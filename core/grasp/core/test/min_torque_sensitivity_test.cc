// The derivative of the minimum-torque solution with respect to the log-weights, against central
// finite differences of the solves themselves, free and at a grip force, with and without load;
// and its physical identity: scaling every weight moves nothing.
#include "grasp/core/models/min_torque_sensitivity.h"

#include <gtest/gtest.h>

#include <cmath>

#include "grasp/core/grasp_error.h"
#include "grasp/core/test/random_grip_conditions.h"

namespace grasp::core {
namespace {

InternalForceCoordinates Solve(MinTorqueProblem problem, const JointWeights& k,
                               std::optional<double> grip_force_n) {
  problem.k = k;
  problem.k_negative = k;
  return grip_force_n ? SolveMinTorqueAtGripForce(problem, *grip_force_n).y
                      : SolveMinTorqueUnconstrained(problem);
}

// Central differences in ln k_j, step h.
InternalForceWeightJacobian FiniteDifferences(const MinTorqueProblem& problem,
                                              std::optional<double> grip_force_n, double h) {
  InternalForceWeightJacobian fd;
  for (int j = 0; j < kNumJoints; ++j) {
    JointWeights plus = problem.k, minus = problem.k;
    plus[j] *= std::exp(h);
    minus[j] *= std::exp(-h);
    fd.col(j) =
        (Solve(problem, plus, grip_force_n) - Solve(problem, minus, grip_force_n)) / (2 * h);
  }
  return fd;
}

struct Case {
  MinTorqueProblem problem;
  std::optional<double> grip_force_n;
};

Case MakeCase(unsigned seed, bool at_grip_force) {
  const test::RandomGripCondition c = test::MakeRandomGripCondition(seed);
  Wrench w_ext = c.w_ext;
  // The free solve needs a load for a non-zero answer.
  if (!at_grip_force && w_ext.isZero(0.0)) w_ext = GravityWrench(2.0, Vector3(0.003, -0.002, 0.0));
  Case out{MakeMinTorqueProblem(c.contacts, c.J, c.k, w_ext), std::nullopt};
  if (at_grip_force) out.grip_force_n = c.grip_force_n;
  return out;
}

void ExpectMatchesFiniteDifferences(unsigned seed, bool at_grip_force) {
  const Case c = MakeCase(seed, at_grip_force);
  const InternalForceCoordinates y = Solve(c.problem, c.problem.k, c.grip_force_n);
  const std::optional<InternalForceWeightJacobian> S =
      MinTorqueWeightSensitivity(c.problem, y, c.grip_force_n);
  ASSERT_TRUE(S.has_value()) << "no derivative at seed " << seed;
  const InternalForceWeightJacobian fd = FiniteDifferences(c.problem, c.grip_force_n, 1e-5);
  const double scale = std::max(S->norm(), y.norm());
  EXPECT_LT((*S - fd).norm(), 1e-5 * scale)
      << "seed " << seed << (at_grip_force ? " at grip force" : " free") << "\nanalytic\n"
      << *S << "\nfinite differences\n"
      << fd;
  // The twelve columns sum to zero: one factor on every weight changes no solution (a property
  // of the solution, not of the formula: it holds only where y is the optimum).
  EXPECT_LT(S->rowwise().sum().norm(), 1e-9 * scale) << "seed " << seed;
}

TEST(MinTorqueWeightSensitivity, FreeSolveMatchesFiniteDifferences) {
  for (unsigned seed = 1; seed <= 40; ++seed) ExpectMatchesFiniteDifferences(seed, false);
}

TEST(MinTorqueWeightSensitivity, GripForceSolveMatchesFiniteDifferences) {
  int checked = 0;
  for (unsigned seed = 1; seed <= 60; ++seed) {
    const Case c = MakeCase(seed, true);
    const InternalForceCoordinates y = Solve(c.problem, c.problem.k, c.grip_force_n);
    if (!MinTorqueWeightSensitivity(c.problem, y, c.grip_force_n)) continue;
    ExpectMatchesFiniteDifferences(seed, true);
    ++checked;
  }
  EXPECT_GE(checked, 50) << "a derivative should exist almost everywhere";
}

TEST(MinTorqueWeightSensitivity, RefusesSignDependentWeights) {
  Case c = MakeCase(3, true);
  c.problem.sign_dependent = true;
  EXPECT_THROW(MinTorqueWeightSensitivity(c.problem, Vector3(1, 0, 0), c.grip_force_n), GraspError);
}

}  // namespace
}  // namespace grasp::core

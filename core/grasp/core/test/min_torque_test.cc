#include "grasp/core/models/min_torque.h"

#include <gtest/gtest.h>

#include <Eigen/SVD>
#include <cmath>
#include <numbers>
#include <random>

#include "grasp/core/grasp_error.h"
#include "grasp/core/hand/default_hand.h"
#include "grasp/core/hand/inverse_kinematics.h"
#include "grasp/core/models/joint_weights.h"
#include "grasp/core/solvers/piecewise_quadratic.h"
#include "grasp/core/statics/external_wrench.h"
#include "grasp/core/statics/grip_force.h"
#include "grasp/core/test/random_grip_conditions.h"

namespace grasp::core {
namespace {

MinTorqueProblem ExampleProblem(WeightPreset preset, const Wrench& w_ext) {
  const TripodContacts contacts = ExampleContacts();
  const HandModel hand = DefaultHandModel();
  const HandPosture posture =
      SolveHandInverseKinematics(hand, DefaultPalmPose(), contacts, DefaultThumbIpAngle());
  return MakeMinTorqueProblem(contacts, ComputeHandJacobian(hand, posture, contacts),
                              PresetWeights(preset), w_ext);
}

TEST(MinTorqueUnconstrained, MatchesTheNormalEquations) {
  for (WeightPreset preset : {WeightPreset::kBiomechanical, WeightPreset::kHeuristic}) {
    const MinTorqueProblem p = ExampleProblem(preset, GravityWrench(2.0));
    const Eigen::Matrix<double, 12, 3> A = p.k.asDiagonal() * p.J.transpose() * p.E;
    const JointTorques b = p.k.asDiagonal() * p.J.transpose() * p.t_v;
    const Vector3 closed_form = -(A.transpose() * A).inverse() * (A.transpose() * b);
    const Vector3 y = SolveMinTorqueUnconstrained(p);
    EXPECT_LT((y - closed_form).norm(), 1e-9 * (1.0 + closed_form.norm()));
  }
}

// The QR solve against the full SVD of A = K J^T E it replaced, on seeded random grasps: the same
// minimum to 1e-12 relative, never costlier beyond rounding, and A^T (A y + b) = 0; with
// sign-dependent weights (a third of the random ones), the piecewise minimum started from either
// is the same.
TEST(MinTorqueUnconstrained, IsTheLeastSquaresMinimumOnRandomGrasps) {
  int sign_dependent = 0;
  for (unsigned seed = 1; seed <= 3000; ++seed) {
    const test::RandomGripCondition c = test::MakeRandomGripCondition(seed);
    const MinTorqueProblem p = MakeMinTorqueProblem(c.contacts, c.J, c.k, c.k_negative, c.w_ext);
    if (p.sign_dependent) {
      ++sign_dependent;
      const Eigen::Matrix<double, 12, 3> B = p.J.transpose() * p.E;
      const JointTorques a = p.J.transpose() * p.t_v;
      const Eigen::JacobiSVD<Eigen::Matrix<double, 12, 3>> svd(
          p.k.asDiagonal() * B, Eigen::ComputeFullU | Eigen::ComputeFullV);
      const Vector3 start = svd.solve(-(p.k.asDiagonal() * a).eval());
      const Vector3 reference = MinimizePiecewiseQuadratic(B, a, p.k, p.k_negative, start);
      const Vector3 y = SolveMinTorqueUnconstrained(p);
      EXPECT_LE(MinTorqueCost(p, y), MinTorqueCost(p, reference) * (1.0 + 1e-12) + 1e-15)
          << "seed " << seed;
      EXPECT_LT((y - reference).norm(), 1e-9 * (1.0 + reference.norm())) << "seed " << seed;
      continue;
    }
    const Eigen::Matrix<double, 12, 3> A = p.k.asDiagonal() * (p.J.transpose() * p.E);
    const JointTorques b = p.k.asDiagonal() * (p.J.transpose() * p.t_v);
    const Eigen::JacobiSVD<Eigen::Matrix<double, 12, 3>> svd(
        A, Eigen::ComputeFullU | Eigen::ComputeFullV);
    const Vector3 reference = svd.solve(-b);
    const Vector3 y = SolveMinTorqueUnconstrained(p);
    ASSERT_LT((y - reference).norm(), 1e-12 * (1.0 + reference.norm())) << "seed " << seed;
    EXPECT_LE(MinTorqueCost(p, y), MinTorqueCost(p, reference) * (1.0 + 1e-14)) << "seed " << seed;
    EXPECT_LE((A.transpose() * (A * y + b)).norm(),
              1e-10 * A.norm() * (A.norm() * y.norm() + b.norm()))
        << "seed " << seed;
  }
  EXPECT_GT(sign_dependent, 300);  // the sign-dependent path was compared too
}

TEST(MinTorqueUnconstrained, NoPerturbationLowersTheCost) {
  const MinTorqueProblem p = ExampleProblem(WeightPreset::kBiomechanical, GravityWrench(2.0));
  const Vector3 y = SolveMinTorqueUnconstrained(p);
  const double best = MinTorqueCost(p, y);
  std::mt19937 rng(23);
  std::normal_distribution<double> g(0.0, 1.0);
  for (int trial = 0; trial < 2000; ++trial) {
    const double scale = std::pow(10.0, -4.0 + 4.0 * trial / 2000.0);
    const Vector3 dy = scale * Vector3(g(rng), g(rng), g(rng));
    EXPECT_GE(MinTorqueCost(p, y + dy), best - 1e-15);
  }
}

TEST(MinTorqueUnconstrained, WithoutExternalWrenchTheMinimumIsZero) {
  const MinTorqueProblem p = ExampleProblem(WeightPreset::kHeuristic, Wrench::Zero());
  EXPECT_LT(SolveMinTorqueUnconstrained(p).norm(), 1e-15);
}

TEST(MinTorqueUnconstrained, RankDeficientTorqueMapIsAnError) {
  MinTorqueProblem p = ExampleProblem(WeightPreset::kHeuristic, GravityWrench(2.0));
  // A hand whose index and middle joints cannot load their contacts: only the thumb block remains,
  // so internal forces that leave the thumb unloaded cost nothing.
  p.J.block<6, 8>(3, 4).setZero();
  EXPECT_THROW(SolveMinTorqueUnconstrained(p), GraspError);
}

// Samples N directions uniformly on the sphere and returns the lowest cost on the constraint
// surface GripForce = c.
double BestSampledCost(const MinTorqueProblem& p, double c, int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  double best = std::numeric_limits<double>::infinity();
  for (int i = 0; i < n; ++i) {
    const Vector3 d(g(rng), g(rng), g(rng));
    const Vector3 y = c / GripForce(p.E, d) * d;
    best = std::min(best, MinTorqueCost(p, y));
  }
  return best;
}

TEST(MinTorqueAtGripForce, NoWorseThanTenThousandSampledDirections) {
  for (WeightPreset preset : {WeightPreset::kBiomechanical, WeightPreset::kHeuristic}) {
    for (double weight : {0.0, 2.0}) {
      for (double c : {1.0, 5.0, 20.0}) {
        const MinTorqueProblem p = ExampleProblem(preset, GravityWrench(weight));
        const GripForceSolution s = SolveMinTorqueAtGripForce(p, c);
        EXPECT_EQ(s.report.status, SolverStatus::kConverged) << s.report.message;
        EXPECT_LE(s.grip_force_error_n, 1e-9 * c);
        EXPECT_NEAR(GripForce(p.E, s.y), c, 1e-9 * c);
        const double sampled = BestSampledCost(p, c, 10000, 99);
        EXPECT_LE(MinTorqueCost(p, s.y), sampled * (1.0 + 1e-12))
            << "preset " << static_cast<int>(preset) << " weight " << weight << " c " << c;
      }
    }
  }
}

TEST(MinTorqueAtGripForce, NoWorseThanSampledDirectionsOnRandomGrasps) {
  // Random contacts reachable by construction: the fingertips of random postures.
  const HandModel hand = DefaultHandModel();
  std::mt19937 rng(31);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  int checked = 0;
  for (int trial = 0; trial < 20; ++trial) {
    HandPosture posture;
    posture.X_OP = DefaultPalmPose();
    for (Finger f : kAllFingers) {
      for (int j = 0; j < 4; ++j) {
        const JointLimit& l = hand.finger(f).limits[j];
        posture.q[4 * FingerIndex(f) + j] = l.lower_rad + unit(rng) * (l.upper_rad - l.lower_rad);
      }
    }
    const auto tips = ComputeFingertipPositions(hand, posture);
    TripodContacts contacts = ExampleContacts();
    for (int i = 0; i < 3; ++i) contacts[i].p_OC = tips[i];
    const Vector3 e1 = tips[1] - tips[0], e2 = tips[2] - tips[0];
    if (e1.cross(e2).norm() < 1e-4) continue;
    const MinTorqueProblem p = MakeMinTorqueProblem(
        contacts, ComputeHandJacobian(hand, posture, contacts),
        PresetWeights(WeightPreset::kHeuristic), GravityWrench(trial % 2 == 0 ? 0.0 : 2.0));
    const GripForceSolution s = SolveMinTorqueAtGripForce(p, 3.0);
    EXPECT_LE(MinTorqueCost(p, s.y), BestSampledCost(p, 3.0, 10000, trial) * (1.0 + 1e-12))
        << "trial " << trial;
    ++checked;
  }
  EXPECT_GE(checked, 15);
}

TEST(MinTorqueAtGripForce, WithoutGravityForcesScaleLinearlyWithTheGripForce) {
  const MinTorqueProblem p = ExampleProblem(WeightPreset::kHeuristic, Wrench::Zero());
  const GripForceSolution one = SolveMinTorqueAtGripForce(p, 1.0);
  for (double c : {0.5, 3.0, 10.0, 100.0}) {
    const GripForceSolution s = SolveMinTorqueAtGripForce(p, c);
    EXPECT_LT((s.y - c * one.y).norm(), 1e-7 * c) << "c = " << c;
    EXPECT_NEAR(MinTorqueCost(p, s.y), c * MinTorqueCost(p, one.y), 1e-9 * c);
  }
}

TEST(MinTorqueAtGripForce, WithoutGravityTheSqueezingSolutionIsReturned) {
  for (WeightPreset preset : {WeightPreset::kBiomechanical, WeightPreset::kHeuristic}) {
    const MinTorqueProblem p = ExampleProblem(preset, Wrench::Zero());
    const GripForceSolution s = SolveMinTorqueAtGripForce(p, 5.0);
    const ContactForces t = p.E * s.y;
    const Vector3 centroid = (p.p_OC[0] + p.p_OC[1] + p.p_OC[2]) / 3.0;
    double squeeze = 0.0;
    for (int i = 0; i < 3; ++i) squeeze += t.segment<3>(3 * i).dot(centroid - p.p_OC[i]);
    EXPECT_GT(squeeze, 0.0);
    // -y costs the same: the choice is the convention, not the optimisation.
    EXPECT_NEAR(MinTorqueCost(p, -s.y), MinTorqueCost(p, s.y), 1e-12);
  }
}

TEST(MinTorqueAtGripForce, WithGravityALargeGripForceApproachesTheNoGravityDirections) {
  const MinTorqueProblem with = ExampleProblem(WeightPreset::kHeuristic, GravityWrench(2.0));
  const MinTorqueProblem without = ExampleProblem(WeightPreset::kHeuristic, Wrench::Zero());
  const Vector3 y0 = SolveMinTorqueAtGripForce(without, 1.0).y;
  double previous = std::numeric_limits<double>::infinity();
  for (double c : {5.0, 20.0, 100.0, 1000.0}) {
    const Vector3 y = SolveMinTorqueAtGripForce(with, c).y;
    const double angle = std::acos(std::clamp(y.normalized().dot(y0.normalized()), -1.0, 1.0));
    EXPECT_LT(angle, previous + 1e-12);
    previous = angle;
  }
  EXPECT_LT(previous, 0.01);
}

TEST(MinTorqueAtGripForce, NonPositiveGripForceIsAnError) {
  const MinTorqueProblem p = ExampleProblem(WeightPreset::kHeuristic, Wrench::Zero());
  for (double c : {0.0, -1.0, std::numeric_limits<double>::quiet_NaN()}) {
    try {
      SolveMinTorqueAtGripForce(p, c);
      FAIL();
    } catch (const GraspError& e) {
      EXPECT_EQ(e.field(), "grip_force");
    }
  }
}

}  // namespace
}  // namespace grasp::core

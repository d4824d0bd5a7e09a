// Sign-dependent weights (paper section 5): K(tau) with one weight per joint for positive and one
// for negative torques. The cost is a convex piecewise quadratic; these tests check the solver
// against dense sampling, the symmetric case, and the sign convention of the default hand.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "grasp/core/hand/default_hand.h"
#include "grasp/core/hand/inverse_kinematics.h"
#include "grasp/core/models/joint_weights.h"
#include "grasp/core/models/min_torque.h"
#include "grasp/core/models/predict_grasp.h"
#include "grasp/core/statics/external_wrench.h"
#include "grasp/core/statics/grip_force.h"

namespace grasp::core {
namespace {

struct Example {
  TripodContacts contacts{ExampleContacts()};
  HandModel hand{DefaultHandModel()};
  HandPosture posture;
  HandJacobian J;
  Example() {
    posture = SolveHandInverseKinematics(hand, DefaultPalmPose(), contacts, DefaultThumbIpAngle());
    J = ComputeHandJacobian(hand, posture, contacts);
  }
};

// Extension three times as costly as flexion at the flexion joints, flexion twice as costly at the
// thumb's first two joints: a pattern that makes several torques change sign in the optimum.
JointWeights NegativeWeights() {
  JointWeights k = PresetWeights(WeightPreset::kBiomechanical);
  JointWeights scale;
  scale << 0.5, 0.5, 3, 3, 1.5, 3, 3, 3, 1.5, 3, 3, 3;
  return k.cwiseProduct(scale);
}

// The cost by its definition, not through the solver's helpers.
double DirectCost(const MinTorqueProblem& p, const Vector3& y, const JointWeights& kp,
                  const JointWeights& kn) {
  const JointTorques tau = p.J.transpose() * (p.t_v + p.E * y);
  double sum = 0.0;
  for (int j = 0; j < kNumJoints; ++j) {
    const double k = tau[j] >= 0.0 ? kp[j] : kn[j];
    sum += k * k * tau[j] * tau[j];
  }
  return std::sqrt(sum);
}

TEST(SignDependentWeights, EqualWeightsGiveTheSymmetricProblem) {
  const Example e;
  const JointWeights k = PresetWeights(WeightPreset::kHeuristic);
  const MinTorqueProblem p = MakeMinTorqueProblem(e.contacts, e.J, k, k, GravityWrench(2.0));
  EXPECT_FALSE(p.sign_dependent);
  const MinTorqueProblem q = MakeMinTorqueProblem(e.contacts, e.J, k, GravityWrench(2.0));
  EXPECT_LT((SolveMinTorqueUnconstrained(p) - SolveMinTorqueUnconstrained(q)).norm(), 1e-15);
}

TEST(SignDependentWeights, CostUsesTheWeightOfEachTorquesSign) {
  const Example e;
  const JointWeights kp = PresetWeights(WeightPreset::kBiomechanical);
  const JointWeights kn = NegativeWeights();
  const MinTorqueProblem p = MakeMinTorqueProblem(e.contacts, e.J, kp, kn, GravityWrench(2.0));
  std::mt19937 rng(5);
  std::normal_distribution<double> g(0.0, 3.0);
  for (int trial = 0; trial < 100; ++trial) {
    const Vector3 y(g(rng), g(rng), g(rng));
    EXPECT_NEAR(MinTorqueCost(p, y), DirectCost(p, y, kp, kn), 1e-12);
  }
}

TEST(SignDependentWeights, UnconstrainedMinimumBeatsDenseSampling) {
  const Example e;
  const JointWeights kp = PresetWeights(WeightPreset::kBiomechanical);
  const JointWeights kn = NegativeWeights();
  for (const Wrench& w : {GravityWrench(2.0), GravityWrench(5.0, Vector3(0.01, -0.02, 0.0))}) {
    const MinTorqueProblem p = MakeMinTorqueProblem(e.contacts, e.J, kp, kn, w);
    const Vector3 y = SolveMinTorqueUnconstrained(p);
    const double best = MinTorqueCost(p, y);
    // A dense grid around the optimum, then random points at every scale.
    const double h = 0.05 * (1.0 + y.norm());
    for (int i = -10; i <= 10; ++i) {
      for (int j = -10; j <= 10; ++j) {
        for (int l = -10; l <= 10; ++l) {
          EXPECT_GE(MinTorqueCost(p, y + h * Vector3(i, j, l) / 10.0), best - 1e-12);
        }
      }
    }
    std::mt19937 rng(11);
    std::normal_distribution<double> g(0.0, 1.0);
    for (int trial = 0; trial < 3000; ++trial) {
      const double scale = std::pow(10.0, -6.0 + 7.0 * trial / 3000.0);
      EXPECT_GE(MinTorqueCost(p, y + scale * Vector3(g(rng), g(rng), g(rng))), best - 1e-12);
    }
    // And it differs from the symmetric solutions at either weight set: the signs matter here.
    const Vector3 y_pos = SolveMinTorqueUnconstrained(MakeMinTorqueProblem(e.contacts, e.J, kp, w));
    const Vector3 y_neg = SolveMinTorqueUnconstrained(MakeMinTorqueProblem(e.contacts, e.J, kn, w));
    EXPECT_GT((y - y_pos).norm(), 1e-3 * y.norm());
    EXPECT_GT((y - y_neg).norm(), 1e-3 * y.norm());
  }
}

TEST(SignDependentWeights, AtGripForceBeatsDenseSamplingOfTheConstraintSurface) {
  const Example e;
  const JointWeights kp = PresetWeights(WeightPreset::kBiomechanical);
  const JointWeights kn = NegativeWeights();
  for (const Wrench& w : {Wrench::Zero().eval(), GravityWrench(2.0)}) {
    const MinTorqueProblem p = MakeMinTorqueProblem(e.contacts, e.J, kp, kn, w);
    const double c = 10.0;
    const GripForceSolution s = SolveMinTorqueAtGripForce(p, c);
    ASSERT_EQ(s.report.status, SolverStatus::kConverged) << s.report.message;
    EXPECT_NEAR(GripForce(p.E, s.y), c, 1e-9 * c);
    const double best = MinTorqueCost(p, s.y);
    // 200 x 400 directions on the sphere, each scaled onto the constraint surface.
    double sampled_best = INFINITY;
    for (int i = 0; i < 200; ++i) {
      const double theta = M_PI * (i + 0.5) / 200.0;
      for (int l = 0; l < 400; ++l) {
        const double phi = 2.0 * M_PI * l / 400.0;
        const Vector3 d(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi),
                        std::cos(theta));
        const Vector3 y = c * d / GripForce(p.E, d);
        sampled_best = std::min(sampled_best, DirectCost(p, y, kp, kn));
      }
    }
    EXPECT_LE(best, sampled_best + 1e-9);
    EXPECT_GT(best, sampled_best - 0.01 * sampled_best);  // and the sampling gets close to it
  }
}

TEST(SignDependentWeights, WithoutLoadTheCheaperOfSqueezingAndPullingWins) {
  const Example e;
  const JointWeights kp = PresetWeights(WeightPreset::kBiomechanical);
  // Extension much cheaper everywhere: pulling the contacts apart must be the prediction.
  const MinTorqueProblem pulling =
      MakeMinTorqueProblem(e.contacts, e.J, kp, 0.2 * kp, Wrench::Zero());
  const MinTorqueProblem pushing =
      MakeMinTorqueProblem(e.contacts, e.J, kp, 5.0 * kp, Wrench::Zero());
  const GripForceSolution a = SolveMinTorqueAtGripForce(pulling, 10.0);
  const GripForceSolution b = SolveMinTorqueAtGripForce(pushing, 10.0);
  EXPECT_LT(MinTorqueCost(pulling, a.y), MinTorqueCost(pulling, -a.y));
  EXPECT_LT(MinTorqueCost(pushing, b.y), MinTorqueCost(pushing, -b.y));
  const auto squeeze = [&](const MinTorqueProblem& p, const Vector3& y) {
    const ContactForces t = p.E * y;
    const Vector3 centroid = (e.contacts[0].p_OC + e.contacts[1].p_OC + e.contacts[2].p_OC) / 3.0;
    double s = 0.0;
    for (int i = 0; i < kNumFingers; ++i)
      s += t.segment<3>(3 * i).dot(centroid - e.contacts[i].p_OC);
    return s;
  };
  EXPECT_GT(squeeze(pushing, b.y), 0.0);
  EXPECT_LT(squeeze(pulling, a.y), 0.0);
}

TEST(SignDependentWeights, PositiveTorqueFlexesTheDefaultHandsFlexionJoints) {
  // The documented convention: a positive joint torque acts towards a larger joint angle, which for
  // the MCP, PIP and DIP flexion joints of index and middle is flexion. From the straight finger
  // (all angles 0) a larger angle moves the fingertip palmar (-z of the palm frame P, z dorsal),
  // and at the example's posture every flexion axis still points the same way as at 0.
  const Example e;
  const HandPosture straight{e.posture.X_OP, JointAngles::Zero()};
  const RigidTransform X_PO = e.posture.X_OP.inverse();
  const auto straight_kinematics = ComputeHandKinematics(e.hand, straight);
  const auto example_kinematics = ComputeHandKinematics(e.hand, e.posture);
  for (int finger : {1, 2}) {
    for (int joint : {1, 2, 3}) {
      HandPosture flexed = straight;
      flexed.q[4 * finger + joint] += 1e-4;
      const Vector3 dp_P = X_PO.linear() * (ComputeFingertipPositions(e.hand, flexed)[finger] -
                                            ComputeFingertipPositions(e.hand, straight)[finger]);
      EXPECT_LT(dp_P.z(), -0.5 * dp_P.norm()) << "finger " << finger << " joint " << joint;
      EXPECT_GT(
          straight_kinematics[finger].axis_O[joint].dot(example_kinematics[finger].axis_O[joint]),
          0.9)
          << "finger " << finger << " joint " << joint;
    }
  }
}

TEST(SignDependentWeights, PredictGraspUsesThemAndValidatesThem) {
  GraspCondition condition;
  condition.w_ext = GravityWrench(2.0);
  const Prediction symmetric = PredictGrasp(condition);
  condition.weights_negative = NegativeWeights();
  const Prediction signed_k = PredictGrasp(condition);
  EXPECT_GT((signed_k.solution.y - symmetric.solution.y).norm(), 1e-3);
  const MinTorqueProblem p = MakeMinTorqueProblem(condition.contacts, signed_k.J, condition.weights,
                                                  *condition.weights_negative, condition.w_ext);
  EXPECT_NEAR(signed_k.solution.cost,
              DirectCost(p, signed_k.solution.y, condition.weights, *condition.weights_negative),
              1e-12);
  condition.weights_negative->coeffRef(3) = -1.0;
  try {
    PredictGrasp(condition);
    FAIL() << "negative weight accepted";
  } catch (const GraspError& error) {
    EXPECT_EQ(error.field(), "weights_negative[3]");
  }
}

}  // namespace
}  // namespace grasp::core

#include "grasp/core/models/predict_grasp.h"

#include <gtest/gtest.h>

#include <limits>
#include <random>
#include <string>
#include <vector>

#include "grasp/core/statics/external_wrench.h"
#include "grasp/core/statics/grasp_matrix.h"

namespace grasp::core {
namespace {

TEST(PredictGrasp, SolutionIsInEquilibriumAndConsistent) {
  GraspCondition condition;
  condition.w_ext = GravityWrench(2.0, Vector3(0.002, 0.001, 0.01));
  for (std::optional<double> grip : {std::optional<double>{}, std::optional<double>{4.0}}) {
    condition.grip_force_n = grip;
    const Prediction p = PredictGrasp(condition);
    const GraspSolution& s = p.solution;
    const GraspMatrix G = ComputeGraspMatrix(condition.contacts);
    EXPECT_LT((G * s.forces + condition.w_ext).norm(), 1e-9);
    EXPECT_LT((s.forces - s.manipulating_forces - s.internal_forces).norm(), 1e-15);
    EXPECT_LT((s.joint_torques - p.J.transpose() * s.forces).norm(), 1e-15);
    EXPECT_NEAR(s.cost, (condition.weights.asDiagonal() * s.joint_torques).norm(), 1e-15);
    if (grip) {
      EXPECT_NEAR(s.grip_force_n, *grip, 1e-9);
    }
    EXPECT_EQ(s.status, SolverStatus::kConverged);
    bool all = true;
    for (const auto& c : s.constraints) all = all && c.unilateral_holds && c.friction_holds;
    EXPECT_EQ(s.stable, all);
  }
}

// What a drawing of the hand needs: the posture's joint positions, whose fingertips are the
// contacts the inverse kinematics reached.
TEST(PredictGrasp, CarriesThePosturesJointPositionsWithTheFingertipsAtTheContacts) {
  GraspCondition condition;
  const Prediction p = PredictGrasp(condition);
  const auto expected = ComputeJointPositions(condition.hand, p.posture);
  for (int f = 0; f < kNumFingers; ++f) {
    for (int k = 0; k <= kJointsPerFinger; ++k) EXPECT_EQ(p.joint_positions[f][k], expected[f][k]);
    EXPECT_LT((p.joint_positions[f][kJointsPerFinger] - condition.contacts[f].p_OC).norm(), 1e-9)
        << "finger " << f;
  }
}

// PredictGraspAtPosture takes J and the joint positions from one forward kinematics: the same,
// bit for bit, as J from ComputeHandJacobian given to PredictGraspWithJacobian.
TEST(PredictGrasp, AtAPostureIsTheSameAsWithTheJacobianComputedApart) {
  GraspCondition condition;
  condition.w_ext = GravityWrench(1.5);
  for (std::optional<double> grip : {std::optional<double>{}, std::optional<double>{4.0}}) {
    condition.grip_force_n = grip;
    const HandPosture posture = PostureOf(condition);
    const Prediction at = PredictGraspAtPosture(condition, posture);
    const Prediction with = PredictGraspWithJacobian(
        condition, posture, ComputeHandJacobian(condition.hand, posture, condition.contacts));
    EXPECT_EQ(at.J, with.J);
    EXPECT_EQ(at.joint_positions, with.joint_positions);
    EXPECT_EQ(at.solution.forces, with.solution.forces);
    EXPECT_EQ(at.solution.cost, with.solution.cost);
    EXPECT_FALSE(at.J.isZero());
  }
}

TEST(PredictGrasp, WithAFixedPostureNormalsDoNotChangeThePrediction) {
  // The cost ignores the surfaces (paper 2.6): only the constraint report may change.
  GraspCondition condition;
  condition.w_ext = GravityWrench(2.0);
  const Prediction base = PredictGrasp(condition);
  condition.joint_angles = base.posture.q;
  std::mt19937 rng(41);
  std::normal_distribution<double> g(0, 1);
  for (int trial = 0; trial < 20; ++trial) {
    for (auto& c : condition.contacts) c.n_O = Vector3(g(rng), g(rng), g(rng)).normalized();
    for (std::optional<double> grip : {std::optional<double>{}, std::optional<double>{3.0}}) {
      condition.grip_force_n = grip;
      GraspCondition reference = condition;
      reference.contacts = ExampleContacts();
      const Prediction a = PredictGrasp(reference);
      const Prediction b = PredictGrasp(condition);
      EXPECT_LT((a.solution.forces - b.solution.forces).norm(), 1e-12);
      EXPECT_EQ(a.solution.cost, b.solution.cost);
    }
  }
}

TEST(PredictGrasp, KhWithoutGravityIsStableForTheExampleGrasp) {
  // The paper's Fig. 9-B: Kh without gravity satisfies both constraints, the thumb force pointing
  // between index and middle.
  GraspCondition condition;
  condition.weights = PresetWeights(WeightPreset::kHeuristic);
  condition.grip_force_n = 5.0;
  const Prediction p = PredictGrasp(condition);
  EXPECT_TRUE(p.solution.stable);
  const Vector3 thumb = FingerForce(p.solution.forces, Finger::kThumb);
  const Vector3 to_virtual_finger =
      (condition.contacts[1].p_OC + condition.contacts[2].p_OC) / 2 - condition.contacts[0].p_OC;
  EXPECT_GT(thumb.normalized().dot(to_virtual_finger.normalized()), std::cos(0.1));
}

TEST(PredictGrasp, InvalidInputNamesTheField) {
  GraspCondition condition;
  condition.contacts[1].n_O = Vector3(0, 0, 0);
  try {
    PredictGrasp(condition);
    FAIL();
  } catch (const GraspError& e) {
    EXPECT_EQ(e.field(), "contacts[1].normal");
  }
  condition = GraspCondition{};
  condition.grip_force_n = -2.0;
  EXPECT_THROW(PredictGrasp(condition), GraspError);
  condition = GraspCondition{};
  condition.w_ext[2] = std::numeric_limits<double>::infinity();
  EXPECT_THROW(PredictGrasp(condition), GraspError);
}

TEST(PredictGrasp, InvalidInputReportsEveryViolationAtOnce) {
  GraspCondition condition;
  condition.contacts[2].friction_coefficient = -1.0;
  condition.weights[4] = 0.0;
  condition.w_ext[0] = std::numeric_limits<double>::quiet_NaN();
  condition.grip_force_n = 2e5;  // beyond kMaxForceN: the one grip-force rule, also the service's
  condition.model = GraspModel::kStableMinTorque;
  condition.stability.margin_rad = 2.0;
  try {
    PredictGrasp(condition);
    FAIL() << "accepted an invalid condition";
  } catch (const GraspError& e) {
    std::vector<std::string> fields;
    for (const RuleViolation& v : e.violations()) fields.push_back(v.field);
    EXPECT_EQ(fields, (std::vector<std::string>{"contacts[2].friction_coefficient", "weights[4]",
                                                "external_wrench.force_n", "grip_force",
                                                "stability.margin_rad"}))
        << e.what();
    EXPECT_EQ(e.field(),
              "contacts[2].friction_coefficient");  // the first, for callers that want one
  }
}

}  // namespace
}  // namespace grasp::core

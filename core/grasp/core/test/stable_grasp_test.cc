// The stability-aware models: stable minimum torque against dense sampling of the constraint
// surface, infeasibility confirmed by sampling, and the trade-off's limits and monotonicity.
#include "grasp/core/models/stable_grasp.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "grasp/core/grasp_error.h"
#include "grasp/core/hand/default_hand.h"
#include "grasp/core/hand/inverse_kinematics.h"
#include "grasp/core/models/predict_grasp.h"
#include "grasp/core/statics/external_wrench.h"
#include "grasp/core/statics/grip_force.h"

namespace grasp::core {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

struct Example {
  TripodContacts contacts{ExampleContacts()};
  MinTorqueProblem problem;
  explicit Example(const Wrench& w_ext = GravityWrench(2.0), double turn_index_rad = 0.0) {
    const Eigen::AngleAxisd turn(turn_index_rad, Vector3::UnitZ());
    contacts[1].n_O = turn * contacts[1].n_O;
    const HandModel hand = DefaultHandModel();
    const HandPosture posture =
        SolveHandInverseKinematics(hand, DefaultPalmPose(), contacts, DefaultThumbIpAngle());
    problem = MakeMinTorqueProblem(contacts, ComputeHandJacobian(hand, posture, contacts),
                                   PresetWeights(WeightPreset::kHeuristic), w_ext);
  }
  double Margin(const Vector3& y) const {
    return SmallestFrictionAngleMargin(contacts, problem.t_v + problem.E * y);
  }
};

// Every direction of a 200 x 400 grid on the sphere, scaled onto the grip-force surface.
template <typename Visit>
void SampleSurface(const MinTorqueProblem& p, double c, Visit visit) {
  for (int i = 0; i < 200; ++i) {
    const double theta = std::numbers::pi * (i + 0.5) / 200.0;
    for (int l = 0; l < 400; ++l) {
      const double phi = 2.0 * std::numbers::pi * l / 400.0;
      const Vector3 d(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi),
                      std::cos(theta));
      visit(Vector3(c * d / GripForce(p.E, d)));
    }
  }
}

TEST(StableMinTorque, KeepsTheMarginAndBeatsEverySampleThatDoes) {
  const Example e;  // Kh, gravity, 5 N: the minimum-torque forces are barely stable (0.5 deg)
  const double c = 5.0;
  const GripForceSolution free = SolveMinTorqueAtGripForce(e.problem, c);
  ASSERT_LT(e.Margin(free.y), 1 * kDeg);
  for (double margin : {2 * kDeg, 8 * kDeg, 15 * kDeg}) {
    StabilityOptions options;
    options.margin_rad = margin;
    const StableSolution s = SolveStableMinTorque(e.contacts, e.problem, c, options);
    ASSERT_NE(s.report.status, SolverStatus::kInfeasible) << s.report.message;
    EXPECT_NEAR(GripForce(e.problem.E, s.y), c, 1e-9 * c);
    EXPECT_GE(e.Margin(s.y), margin - 1e-12);
    EXPECT_NEAR(s.min_margin_rad, e.Margin(s.y), 1e-15);
    const double cost = MinTorqueCost(e.problem, s.y);
    EXPECT_GT(cost, MinTorqueCost(e.problem, free.y));  // stability costs torque here
    double sampled = INFINITY;
    SampleSurface(e.problem, c, [&](const Vector3& y) {
      if (e.Margin(y) >= margin) sampled = std::min(sampled, MinTorqueCost(e.problem, y));
    });
    ASSERT_TRUE(std::isfinite(sampled));
    EXPECT_LE(cost, sampled + 1e-9) << "margin " << margin;
    EXPECT_GT(cost, 0.97 * sampled) << "margin " << margin;
  }
}

TEST(StableMinTorque, AStableMinimumTorqueSolutionIsReturnedAsItIs) {
  const Example e(Wrench::Zero());  // Kh without gravity: stable (claim 4, central layout)
  const GripForceSolution free = SolveMinTorqueAtGripForce(e.problem, 5.0);
  ASSERT_GT(e.Margin(free.y), 0.0);
  const StableSolution s = SolveStableMinTorque(e.contacts, e.problem, 5.0);
  EXPECT_EQ(s.y, free.y);
  EXPECT_NE(s.report.message.find("inactive"), std::string::npos);
}

TEST(StableMinTorque, ReportsWhenNoStableSolutionExists) {
  // The index surface turned 70 deg: with mu = 1 no internal force keeps all three forces within
  // 20 deg of their normals.
  const Example e(GravityWrench(2.0), 70 * kDeg);
  StabilityOptions options;
  options.margin_rad = 25 * kDeg;
  const StableSolution s = SolveStableMinTorque(e.contacts, e.problem, 5.0, options);
  EXPECT_EQ(s.report.status, SolverStatus::kInfeasible);
  EXPECT_NE(s.report.message.find("no stable solution"), std::string::npos) << s.report.message;
  // Sampling confirms: nothing reaches the margin, and nothing is more stable than what it
  // returned.
  double most = -INFINITY;
  SampleSurface(e.problem, 5.0, [&](const Vector3& y) { most = std::max(most, e.Margin(y)); });
  EXPECT_LT(most, options.margin_rad);
  EXPECT_GE(s.min_margin_rad, most - 1e-6);
  EXPECT_NEAR(GripForce(e.problem.E, s.y), 5.0, 1e-9);
  // The same layout with a margin it can keep is solved.
  options.margin_rad = std::max(0.0, most - 5 * kDeg);
  EXPECT_NE(SolveStableMinTorque(e.contacts, e.problem, 5.0, options).report.status,
            SolverStatus::kInfeasible);
}

TEST(TorqueStabilityTradeoff, ZeroWeightIsMinimumTorqueAndMoreWeightBuysStabilityWithTorque) {
  const Example e;
  const double c = 5.0;
  StabilityOptions options;
  const StableSolution zero = SolveTorqueStabilityTradeoff(e.contacts, e.problem, c, options);
  EXPECT_EQ(zero.y, SolveMinTorqueAtGripForce(e.problem, c).y);
  double previous_margin = e.Margin(zero.y), previous_cost = MinTorqueCost(e.problem, zero.y);
  for (double lambda : {0.001, 0.003, 0.01, 0.03, 0.1, 1.0}) {
    options.weight_nm_per_rad = lambda;
    const StableSolution s = SolveTorqueStabilityTradeoff(e.contacts, e.problem, c, options);
    const double margin = e.Margin(s.y), cost = MinTorqueCost(e.problem, s.y);
    // A weighted sum's optima move monotonically along the Pareto front.
    EXPECT_GE(margin, previous_margin - 1e-6) << lambda;
    EXPECT_GE(cost, previous_cost - 1e-9) << lambda;
    // And it is the optimum: no sample of the surface does better.
    double sampled = INFINITY;
    SampleSurface(e.problem, c, [&](const Vector3& y) {
      sampled = std::min(sampled, MinTorqueCost(e.problem, y) - lambda * e.Margin(y));
    });
    EXPECT_LE(cost - lambda * margin, sampled + 1e-9) << lambda;
    previous_margin = margin;
    previous_cost = cost;
  }
  // A large weight approaches the most stable grasp.
  double most = -INFINITY;
  SampleSurface(e.problem, c, [&](const Vector3& y) { most = std::max(most, e.Margin(y)); });
  EXPECT_GT(previous_margin, most - 0.5 * kDeg);
}

TEST(StabilityModels, ArePredictGraspModelsThatNeedAGripForceAndValidOptions) {
  GraspCondition condition;
  condition.w_ext = GravityWrench(2.0);
  condition.model = GraspModel::kStableMinTorque;
  EXPECT_THROW(PredictGrasp(condition), GraspError);
  condition.grip_force_n = 5.0;
  condition.stability.margin_rad = 0.1;
  const Prediction p = PredictGrasp(condition);
  EXPECT_EQ(p.model, GraspModel::kStableMinTorque);
  EXPECT_TRUE(p.solution.stable);
  for (const auto& c : p.solution.constraints)
    EXPECT_GE(c.friction_angle_margin_rad.value(), 0.1 - 1e-12);
  condition.stability.margin_rad = -0.1;
  try {
    PredictGrasp(condition);
    FAIL();
  } catch (const GraspError& error) {
    EXPECT_EQ(error.field(), "stability.margin_rad");
  }
  condition.stability.margin_rad = 0.0;
  condition.model = GraspModel::kTorqueStabilityTradeoff;
  condition.stability.weight_nm_per_rad = -1.0;
  EXPECT_THROW(PredictGrasp(condition), GraspError);
  condition.stability.weight_nm_per_rad = 0.05;
  EXPECT_EQ(PredictGrasp(condition).model, GraspModel::kTorqueStabilityTradeoff);
}

}  // namespace
}  // namespace grasp::core

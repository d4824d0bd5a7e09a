// A prediction never holds NaN or Inf (issue 15 item 7): at the largest magnitudes the input rules
// accept every model's prediction is finite, just beyond them the rules refuse, and a hand whose
// Jacobian is zero at the contacts is refused at a grip force as it is without one.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "grasp/core/analysis/valid_focus_map.h"
#include "grasp/core/grasp_error.h"
#include "grasp/core/input_rules.h"
#include "grasp/core/models/predict_grasp.h"
#include "grasp/core/statics/external_wrench.h"

namespace grasp::core {
namespace {

// Every number a prediction carries.
bool AllFinite(const Prediction& p) {
  const GraspSolution& s = p.solution;
  bool finite = p.J.allFinite() && p.posture.q.allFinite() && s.forces.allFinite() &&
                s.manipulating_forces.allFinite() && s.internal_forces.allFinite() &&
                s.joint_torques.allFinite() && s.y.allFinite() && std::isfinite(s.cost) &&
                std::isfinite(s.grip_force_n);
  for (int i = 0; i < kNumFingers; ++i) {
    const ContactConstraintReport& r = s.constraints[i];
    finite = finite && std::isfinite(r.normal_force_n) && std::isfinite(r.tangential_force_n) &&
             std::isfinite(r.friction_margin_n) && std::isfinite(r.torsional_margin_nm) &&
             std::isfinite(s.normal_torques_nm[i]) &&
             (!r.friction_angle_margin_rad || std::isfinite(*r.friction_angle_margin_rad));
  }
  if (s.focus.defined)
    finite = finite && s.focus.p_OF.allFinite() && std::isfinite(s.focus.residual_m);
  return finite;
}

// The largest load, weights and friction accepted, at the largest grip force.
GraspCondition AtTheLimits() {
  GraspCondition c;
  Wrench w;
  w << 0.0, 0.0, -kMaxForceN, kMaxTorqueNm / std::sqrt(3.0), -kMaxTorqueNm / std::sqrt(3.0),
      kMaxTorqueNm / std::sqrt(3.0);
  c.w_ext = w;
  c.weights = JointWeights::Constant(kMaxJointWeight);
  for (Contact& contact : c.contacts) contact.friction_coefficient = kMaxFrictionCoefficient;
  c.grip_force_n = kMaxForceN;
  c.stability.margin_rad = 1.5;
  c.stability.weight_nm_per_rad = kMaxStabilityWeightNmPerRad;
  return c;
}

TEST(FinitePredictions, EveryModelIsFiniteAtTheLargestAcceptedMagnitudes) {
  for (GraspModel model : {GraspModel::kMinimumTorque, GraspModel::kVirtualFinger,
                           GraspModel::kStableMinTorque, GraspModel::kTorqueStabilityTradeoff}) {
    GraspCondition c = AtTheLimits();
    c.model = model;
    const Prediction p = PredictGrasp(c);
    EXPECT_TRUE(AllFinite(p)) << DescribeModel(model).display_name;
    c.weights_negative = JointWeights::Constant(1.0);  // sign-dependent, 1e6 apart
    EXPECT_TRUE(AllFinite(PredictGrasp(c)))
        << DescribeModel(model).display_name << ", sign-dependent";
  }
  GraspCondition soft = AtTheLimits();
  for (Contact& contact : soft.contacts) {
    contact.model = ContactModel::kSoftFinger;
    contact.torsional_friction_m = kMaxTorsionalFrictionM;
  }
  EXPECT_TRUE(AllFinite(PredictGrasp(soft))) << "soft fingers";
  soft.grip_force_n.reset();
  EXPECT_TRUE(AllFinite(PredictGrasp(soft))) << "soft fingers, free";
}

// The field of each violation of a condition.
std::vector<std::string> Refused(const GraspCondition& c) {
  try {
    PredictGrasp(c);
  } catch (const GraspError& e) {
    std::vector<std::string> fields;
    for (const RuleViolation& v : e.violations()) fields.push_back(v.field);
    return fields;
  }
  return {};
}

TEST(FinitePredictions, MagnitudesBeyondTheLimitsAreRefusedNamingTheirField) {
  GraspCondition c;
  c.w_ext << 0.0, 0.0, -1.0, 1e308, 0.0, 0.0;
  EXPECT_EQ(Refused(c), std::vector<std::string>{"external_wrench.torque_nm"});
  c.w_ext << 0.0, 0.0, -2 * kMaxForceN, 0.0, 0.0, 0.0;
  EXPECT_EQ(Refused(c), std::vector<std::string>{"external_wrench.force_n"});
  c = GraspCondition{};
  c.weights[7] = 1e308;
  c.contacts[2].friction_coefficient = 1e308;
  EXPECT_EQ(Refused(c),
            (std::vector<std::string>{"contacts[2].friction_coefficient", "weights[7]"}));
  c = GraspCondition{};
  c.hand.fingers[1].joint_rows[0].a_m = 1e300;
  EXPECT_EQ(Refused(c), std::vector<std::string>{"hand.fingers[1].joint_rows[0]"});

  FocusGrid grid;
  grid.u_min_m = -1e308;
  grid.v_max_m = 1e308;
  try {
    ComputeValidFocusMap(ExampleContacts(), grid);
    FAIL() << "a grid of +-1e308 m was accepted";
  } catch (const GraspError& e) {
    ASSERT_EQ(e.violations().size(), 2u) << e.what();
    EXPECT_EQ(e.violations()[0].field, "grid.u_min_m");
    EXPECT_EQ(e.violations()[1].field, "grid.v_max_m");
  }
  grid.u_min_m = -kMaxPositionM;
  grid.v_max_m = kMaxPositionM;
  EXPECT_NO_THROW(ComputeValidFocusMap(ExampleContacts(), grid));
}

// The focus map polls its stop before each row.
TEST(FinitePredictions, TheFocusMapStopsWhenAsked) {
  FocusGrid grid;
  int polls = 0;
  EXPECT_TRUE(
      ComputeValidFocusMap(ExampleContacts(), grid, [&] { return ++polls > 1000; }).has_value());
  EXPECT_EQ(polls, grid.v_count);
  polls = 0;
  EXPECT_FALSE(
      ComputeValidFocusMap(ExampleContacts(), grid, [&] { return ++polls > 3; }).has_value());
  EXPECT_EQ(polls, 4);
}

// With the Jacobian zero at the contacts no internal force costs any torque: refused free (the
// rank rule), and now at a grip force too, by every model that minimises torque; the
// virtual-finger model, whose forces do not depend on the torques, still answers.
TEST(FinitePredictions, AZeroJacobianIsRefusedAtAGripForceAsWithout) {
  GraspCondition c;
  c.w_ext = GravityWrench(2.0);
  const HandPosture posture = PostureOf(c);
  const HandJacobian zero = HandJacobian::Zero();
  EXPECT_THROW(PredictGraspWithJacobian(c, posture, zero), GraspError);
  c.grip_force_n = 5.0;
  for (GraspModel model : {GraspModel::kMinimumTorque, GraspModel::kStableMinTorque,
                           GraspModel::kTorqueStabilityTradeoff}) {
    c.model = model;
    try {
      (void)PredictGraspWithJacobian(c, posture, zero);
      ADD_FAILURE() << DescribeModel(model).display_name << " answered";
    } catch (const GraspError& e) {
      EXPECT_NE(std::string(e.what()).find("rank below 3"), std::string::npos) << e.what();
    }
    c.weights_negative = JointWeights::Constant(2.0);
    EXPECT_THROW(PredictGraspWithJacobian(c, posture, zero), GraspError) << "sign-dependent";
    c.weights_negative.reset();
  }
  c.model = GraspModel::kVirtualFinger;
  EXPECT_TRUE(AllFinite(PredictGraspWithJacobian(c, posture, zero)));
}

}  // namespace
}  // namespace grasp::core

// Warnings: the input corrections (near-unit normals) and what a result's reader should know (no
// load, an undefined focus, a posture at a joint limit), through PredictGrasp for every model.
#include "grasp/core/models/prediction_warnings.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "grasp/core/grasp_error.h"
#include "grasp/core/statics/external_wrench.h"

namespace grasp::core {
namespace {

std::vector<WarningReason> Reasons(const Warnings& warnings) {
  std::vector<WarningReason> reasons;
  for (const Warning& w : warnings) reasons.push_back(w.reason);
  return reasons;
}

GraspCondition Loaded() {
  GraspCondition condition;
  condition.w_ext = GravityWrench(2.0, Vector3(0.002, 0.001, 0.01));
  return condition;
}

TEST(PredictionWarnings, NoLoadAndNoGripForceSaysTheForcesAreZeroByTheModel) {
  const Prediction p = PredictGrasp(GraspCondition{});
  EXPECT_EQ(p.solution.forces.norm(), 0.0);
  ASSERT_EQ(Reasons(p.warnings), std::vector<WarningReason>{WarningReason::kNoLoad});
  EXPECT_NE(p.warnings[0].message.find("every contact force is zero"), std::string::npos)
      << p.warnings[0].message;

  GraspCondition gripped;
  gripped.grip_force_n = 5.0;
  EXPECT_TRUE(PredictGrasp(gripped).warnings.empty());
  EXPECT_TRUE(PredictGrasp(Loaded()).warnings.empty());
}

TEST(PredictionWarnings, EveryModelCarriesThem) {
  for (const ModelDescription& model : GraspModels()) {
    if (model.needs_grip_force) continue;  // a grip force is a load
    GraspCondition condition;
    condition.model = model.model;
    EXPECT_EQ(Reasons(PredictGrasp(condition).warnings),
              std::vector<WarningReason>{WarningReason::kNoLoad})
        << model.key;
  }
}

TEST(PredictionWarnings, AnUndefinedFocusUnderLoadIsSaid) {
  const GraspCondition condition = Loaded();
  Prediction p = PredictGrasp(condition);
  ASSERT_TRUE(p.solution.focus.defined);
  Warnings warnings;
  AppendPredictionWarnings(condition, p, &warnings);
  EXPECT_TRUE(warnings.empty());
  p.solution.focus = ForceFocus{};  // undefined, as when fewer than two forces lie in the plane
  AppendPredictionWarnings(condition, p, &warnings);
  ASSERT_EQ(Reasons(warnings), std::vector<WarningReason>{WarningReason::kFocusUndefined});
  EXPECT_EQ(warnings[0].field, "focus");
}

TEST(PredictionWarnings, AJointAtOrBeyondALimitIsNamed) {
  GraspCondition condition = Loaded();
  const HandPosture solved = PostureOf(condition);
  condition.joint_angles = solved.q;
  condition.X_OP = solved.X_OP;
  ASSERT_TRUE(PredictGrasp(condition).warnings.empty());
  const JointLimit& index2 = condition.hand.finger(Finger::kIndex).limits[1];
  (*condition.joint_angles)[5] = index2.upper_rad;  // index joint 2
  (*condition.joint_angles)[8] =
      condition.hand.finger(Finger::kMiddle).limits[0].lower_rad - 0.1;  // middle joint 1
  const Prediction p = PredictGrasp(condition);
  ASSERT_EQ(Reasons(p.warnings), (std::vector<WarningReason>{WarningReason::kPostureAtJointLimit,
                                                             WarningReason::kPostureAtJointLimit}));
  EXPECT_EQ(p.warnings[0].field, "posture.joint_angles_rad[5]");
  EXPECT_NE(p.warnings[0].message.find("index joint 2 at its upper limit"), std::string::npos)
      << p.warnings[0].message;
  EXPECT_EQ(p.warnings[1].field, "posture.joint_angles_rad[8]");
  EXPECT_NE(p.warnings[1].message.find("middle joint 1 beyond its lower limit"), std::string::npos)
      << p.warnings[1].message;
}

TEST(NormaliseNearUnitNormals, WithinOnePerMilleMadeUnitWithAWarningBeyondRefused) {
  const GraspCondition exact = Loaded();
  GraspCondition near = exact;
  near.contacts[1].n_O *= 1.0 + 5e-4;
  near.contacts[2].n_O *= 1.0 - 5e-7;  // within the unit tolerance: left alone, no warning
  NormaliseNearUnitNormals(&near.contacts, &near.input_warnings);
  ASSERT_EQ(near.input_warnings.size(), 1u);
  EXPECT_EQ(near.input_warnings[0].reason, WarningReason::kNormalNormalised);
  EXPECT_EQ(near.input_warnings[0].field, "contacts[1].normal");
  EXPECT_NE(near.input_warnings[0].message.find("|n| was 1.0005"), std::string::npos)
      << near.input_warnings[0].message;
  EXPECT_NEAR(near.contacts[1].n_O.norm(), 1.0, 1e-15);
  EXPECT_LT((near.contacts[1].n_O - exact.contacts[1].n_O).norm(), 1e-15);
  EXPECT_EQ(near.contacts[2].n_O, exact.contacts[2].n_O * (1.0 - 5e-7));

  // The prediction starts with the input's warnings, and equals the exact one's.
  const Prediction p = PredictGrasp(near);
  ASSERT_EQ(Reasons(p.warnings), std::vector<WarningReason>{WarningReason::kNormalNormalised});
  EXPECT_LT((p.solution.forces - PredictGrasp(exact).solution.forces).norm(), 1e-12);

  GraspCondition far = exact;
  far.contacts[0].n_O *= 1.0 + 2e-3;
  Warnings warnings;
  NormaliseNearUnitNormals(&far.contacts, &warnings);
  EXPECT_TRUE(warnings.empty());
  try {
    PredictGrasp(far);
    FAIL() << "a normal 2e-3 off unit length was accepted";
  } catch (const GraspError& e) {
    EXPECT_EQ(e.field(), "contacts[0].normal");
    EXPECT_NE(e.rule().find("|n| = 1.002"), std::string::npos) << e.rule();
    EXPECT_NE(e.rule().find("within 0.001 of unit length are normalised"), std::string::npos)
        << e.rule();
  }
  Vector3 not_finite(std::nan(""), 0.0, 1.0);
  EXPECT_FALSE(NormaliseNearUnitNormal(&not_finite));
}

}  // namespace
}  // namespace grasp::core

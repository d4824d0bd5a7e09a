// The input rules return every violation, not the first one: one call reports all that is wrong.
#include "grasp/core/input_rules.h"

#include <gtest/gtest.h>

#include <limits>
#include <set>
#include <string>

#include "grasp/core/models/predict_grasp.h"

namespace grasp::core {
namespace {

std::set<std::string> Fields(const RuleViolations& violations) {
  std::set<std::string> fields;
  for (const RuleViolation& v : violations) fields.insert(v.field);
  return fields;
}

TEST(InputRules, AConditionReportsEveryBrokenRuleAtOnce) {
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  GraspCondition c;
  c.contacts[0].n_O = Vector3(0.0, 2.0, 0.0);  // not unit
  c.contacts[0].friction_coefficient = -1.0;   // and not > 0: the same contact, twice
  c.contacts[2].p_OC.x() = kNaN;               // another contact
  c.hand.fingers[1].joint_rows[2].a_m = kNaN;  // two rows of one finger
  c.hand.fingers[1].joint_rows[3].d_m = kNaN;
  c.hand.fingers[2].limits[0].lower_rad = 1.0;  // lower > upper
  c.hand.fingers[2].limits[0].upper_rad = 0.0;
  c.X_OP.linear() *= 2.0;  // not a rotation
  c.weights[3] = 0.0;
  c.weights[7] = -2.0;
  c.w_ext[4] = kNaN;
  c.grip_force_n = -1.0;
  c.model = GraspModel::kStableMinTorque;
  c.stability.margin_rad = 2.0;
  try {
    ValidateGraspCondition(c);
    FAIL() << "no throw";
  } catch (const GraspError& e) {
    const std::set<std::string> expected = {"contacts[0].normal",
                                            "contacts[0].friction_coefficient",
                                            "contacts[2].position_m",
                                            "hand.fingers[1].joint_rows[2]",
                                            "hand.fingers[1].joint_rows[3]",
                                            "hand.fingers[2].limits[0]",
                                            "palm_pose",
                                            "weights[3]",
                                            "weights[7]",
                                            "external_wrench.torque_nm",
                                            "grip_force",
                                            "stability.margin_rad"};
    EXPECT_EQ(Fields(e.violations()), expected) << e.what();
    EXPECT_EQ(e.violations().size(), expected.size()) << e.what();
  }
}

TEST(InputRules, EachValidatorCollectsBeforeItThrows) {
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  Contact contact;
  contact.p_OC.y() = kNaN;
  contact.n_O = Vector3(kNaN, 0.0, 1.0);
  contact.friction_coefficient = 0.0;
  contact.torsional_friction_m = -1.0;
  RuleViolations out;
  CheckContact(contact, "c", &out);
  EXPECT_EQ(Fields(out),
            (std::set<std::string>{"c.position_m", "c.normal", "c.friction_coefficient",
                                   "c.torsional_friction_m"}));
  EXPECT_EQ(out.size(), 4u);  // a non-finite normal is not also reported as not unit
  try {
    ValidateContact(contact, "c");
    FAIL() << "no throw";
  } catch (const GraspError& e) {
    EXPECT_EQ(e.violations().size(), 4u);
  }

  RigidTransform X = RigidTransform::Identity();
  X.linear() = -Matrix3::Identity();  // a reflection
  out.clear();
  CheckRigidTransform(X, "pose", &out);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_NE(out[0].rule.find("det R = -1"), std::string::npos) << out[0].rule;
  out.clear();
  CheckRigidTransform(RigidTransform::Identity(), "pose", &out);
  EXPECT_TRUE(out.empty());
}

}  // namespace
}  // namespace grasp::core

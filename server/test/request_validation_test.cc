#include "server/request_validation.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "tests/support/example_requests.h"

namespace grasp::server {
namespace {

const double kNan = std::numeric_limits<double>::quiet_NaN();
const double kInf = std::numeric_limits<double>::infinity();

// The fields named by the violations of a condition under "condition".
std::vector<std::string> Fields(const v1::GraspCondition& condition) {
  std::vector<std::string> fields;
  for (const FieldViolation& v : ValidateCondition(condition, "condition"))
    fields.push_back(v.field);
  return fields;
}

TEST(RequestValidation, TheExampleIsValid) {
  EXPECT_TRUE(ValidateCondition(test::ExampleConditionMessage(), "condition").empty());
}

TEST(RequestValidation, NonFiniteNumbersNameTheirField) {
  v1::GraspCondition c = test::ExampleConditionMessage();
  c.mutable_contacts(1)->mutable_position_m()->set_y(kNan);
  c.mutable_contacts(2)->mutable_normal()->set_x(kInf);
  EXPECT_EQ(Fields(c), (std::vector<std::string>{"condition.contacts[1].position_m",
                                                 "condition.contacts[2].normal"}));
}

TEST(RequestValidation, ZeroAndNonUnitNormals) {
  v1::GraspCondition c = test::ExampleConditionMessage();
  c.mutable_contacts(0)->clear_normal();
  c.mutable_contacts(2)->mutable_normal()->set_x(0.9);
  const FieldViolations v = ValidateCondition(c, "condition");
  ASSERT_EQ(v.size(), 2u);
  EXPECT_EQ(v[0].field, "condition.contacts[0].normal");
  EXPECT_NE(v[0].description.find("unit vector"), std::string::npos) << v[0].description;
  EXPECT_EQ(v[1].field, "condition.contacts[2].normal");
}

TEST(RequestValidation, CoincidentAndCollinearContacts) {
  v1::GraspCondition c = test::ExampleConditionMessage();
  *c.mutable_contacts(2)->mutable_position_m() = c.contacts(1).position_m();
  EXPECT_EQ(Fields(c), std::vector<std::string>{"condition.contacts"});
  c = test::ExampleConditionMessage();
  c.mutable_contacts(0)->mutable_position_m()->set_y(0.02);  // all three on y = 0.02
  const FieldViolations v = ValidateCondition(c, "condition");
  ASSERT_EQ(v.size(), 1u);
  EXPECT_NE(v[0].description.find("collinear"), std::string::npos);
}

TEST(RequestValidation, NonPositiveFrictionWeightsAndGripForce) {
  v1::GraspCondition c = test::ExampleConditionMessage();
  c.mutable_contacts(1)->set_friction_coefficient(0.0);
  auto* w = c.mutable_weights()->mutable_custom();
  for (int j = 0; j < 12; ++j) w->add_values(j == 7 ? -1.0 : 1.0);
  c.set_grip_force_n(0.0);
  EXPECT_EQ(Fields(c), (std::vector<std::string>{"condition.contacts[1].friction_coefficient",
                                                 "condition.weights.custom.values[7]",
                                                 "condition.grip_force_n"}));
  c.set_grip_force_n(-3.0);
  c.mutable_contacts(1)->set_friction_coefficient(kNan);
  EXPECT_EQ(Fields(c).size(), 3u);
}

TEST(RequestValidation, WrongCounts) {
  v1::GraspCondition c = test::ExampleConditionMessage();
  c.mutable_contacts()->RemoveLast();
  c.mutable_weights()->mutable_custom()->add_values(1.0);
  EXPECT_EQ(Fields(c),
            (std::vector<std::string>{"condition.contacts", "condition.weights.custom.values"}));
  c = test::ExampleConditionMessage();
  c.mutable_full_hand()->add_fingers();
  EXPECT_EQ(Fields(c), std::vector<std::string>{"condition.full_hand.fingers"});
}

TEST(RequestValidation, SignDependentWeightsNeedTwelvePositiveValuesEach) {
  v1::GraspCondition c = test::ExampleConditionMessage();
  auto* w = c.mutable_weights()->mutable_sign_dependent();
  for (int j = 0; j < 12; ++j) w->add_positive_torque(j == 4 ? 0.0 : 1.0);
  for (int j = 0; j < 11; ++j) w->add_negative_torque(1.0);
  EXPECT_EQ(Fields(c),
            (std::vector<std::string>{"condition.weights.sign_dependent.positive_torque[4]",
                                      "condition.weights.sign_dependent.negative_torque"}));
  w->set_positive_torque(4, 2.0);
  w->add_negative_torque(3.0);
  EXPECT_TRUE(Fields(c).empty());
}

TEST(RequestValidation, UnknownEnumValues) {
  v1::GraspCondition c = test::ExampleConditionMessage();
  c.mutable_weights()->set_preset(static_cast<v1::WeightPreset>(7));
  c.set_model(static_cast<v1::Model>(9));
  EXPECT_EQ(Fields(c), (std::vector<std::string>{"condition.weights.preset", "condition.model"}));
}

TEST(RequestValidation, AbsurdMagnitudes) {
  v1::GraspCondition c = test::ExampleConditionMessage();
  c.mutable_contacts(0)->mutable_position_m()->set_x(35.0);  // millimetres sent as metres
  c.mutable_object_weight()->set_weight_n(1e7);
  EXPECT_EQ(Fields(c), (std::vector<std::string>{"condition.contacts[0].position_m",
                                                 "condition.object_weight.weight_n"}));
}

TEST(RequestValidation, PalmPoseRules) {
  v1::GraspCondition c = test::ExampleConditionMessage();
  c.mutable_palm_pose()->mutable_pose()->mutable_orientation()->set_w(0.5);
  c.mutable_palm_pose()->set_thumb_ip_angle_rad(3.0);
  EXPECT_EQ(Fields(c), (std::vector<std::string>{"condition.palm_pose.pose.orientation",
                                                 "condition.palm_pose.thumb_ip_angle_rad"}));
}

TEST(RequestValidation, FullHandWhoseFingertipsMissTheContacts) {
  v1::GraspCondition c = test::ExampleConditionMessage();
  v1::FullHand* hand = c.mutable_full_hand();
  for (int f = 0; f < 3; ++f) {
    v1::FingerSpec* finger = hand->add_fingers();
    for (int j = 0; j < 4; ++j) {
      finger->add_joint_rows()->set_a_m(0.02);
      finger->add_joint_angles_rad(0.1);
    }
  }
  const FieldViolations v = ValidateCondition(c, "condition");
  ASSERT_EQ(v.size(), 3u);
  EXPECT_EQ(v[0].field, "condition.full_hand.fingers[0]");
  EXPECT_NE(v[0].description.find("fingertip lies"), std::string::npos);
}

// A repeated field far too long is one violation with its count, not one per entry (a million
// free_joints made a million violations: ~480 MB of them before the status was capped).
TEST(RequestValidation, AListFarTooLongIsOneViolationWithItsCount) {
  v1::FitWeightsRequest fit;
  v1::BatchCondition* bc = fit.add_conditions();
  *bc->mutable_condition() = test::ExampleConditionMessage();
  for (int i = 0; i < 1000000; ++i) fit.add_free_joints(99);
  FieldViolations v = ValidateFitWeightsRequest(fit, 10000);
  std::vector<std::string> on_free_joints;
  for (const FieldViolation& one : v) {
    if (one.field.rfind("free_joints", 0) == 0)
      on_free_joints.push_back(one.field + ": " + one.description);
  }
  ASSERT_EQ(on_free_joints.size(), 1u);
  EXPECT_EQ(on_free_joints[0], "free_joints: at most 12 joints, each once, got 1000000 entries");
  // Twelve entries or fewer are checked one by one.
  fit.clear_free_joints();
  fit.add_free_joints(3);
  fit.add_free_joints(3);
  fit.add_free_joints(12);
  on_free_joints.clear();
  for (const FieldViolation& one : ValidateFitWeightsRequest(fit, 10000)) {
    if (one.field.rfind("free_joints", 0) == 0) on_free_joints.push_back(one.field);
  }
  EXPECT_EQ(on_free_joints, (std::vector<std::string>{"free_joints[1]", "free_joints[2]"}));

  v1::GraspCondition c = test::ExampleConditionMessage();
  v1::FingerSpec* finger = c.mutable_full_hand()->add_fingers();
  for (int j = 0; j < 100000; ++j) finger->add_joint_angles_rad(kNan);
  v = ValidateCondition(c, "condition");
  EXPECT_LE(v.size(), 3u) << "one count per list, not one per non-finite angle";
}

// The field names of a batch condition's violations are built only when a rule is broken; each
// still names its field in full.
TEST(RequestValidation, ABatchConditionsViolationsNameTheirFieldsInFull) {
  v1::BatchCondition bc;
  *bc.mutable_condition() = test::ExampleConditionMessage();
  EXPECT_TRUE(ValidateBatchCondition(bc, 7).empty());
  for (int f = 0; f < 3; ++f) {
    v1::Vector3* force = bc.mutable_observed()->add_forces_n();
    force->set_x(f == 1 ? kNan : 1.0);
  }
  bc.mutable_condition()->mutable_contacts(2)->mutable_position_m()->set_y(kNan);
  bc.mutable_condition()->mutable_contacts(0)->set_friction_coefficient(-1.0);
  std::vector<std::string> fields;
  for (const FieldViolation& v : ValidateBatchCondition(bc, 7)) fields.push_back(v.field);
  EXPECT_EQ(fields,
            (std::vector<std::string>{"conditions[7].condition.contacts[0].friction_coefficient",
                                      "conditions[7].condition.contacts[2].position_m",
                                      "conditions[7].observed.forces_n[1]"}));
}

TEST(RequestValidation, FitStallEvaluationsLieInTheirRange) {
  v1::FitWeightsRequest fit;
  *fit.add_conditions()->mutable_condition() = test::ExampleConditionMessage();
  const auto on_stall = [&] {
    std::vector<std::string> found;
    for (const FieldViolation& one : ValidateFitWeightsRequest(fit, 10000)) {
      if (one.field == "stall_evaluations") found.push_back(one.description);
    }
    return found;
  };
  for (int ok : {0, 1, 200, 100000}) {
    fit.set_stall_evaluations(ok);
    EXPECT_TRUE(on_stall().empty()) << ok;
  }
  fit.set_stall_evaluations(-1);
  EXPECT_EQ(on_stall(), std::vector<std::string>{"must lie in 0..100000 (0: the default), got -1"});
  fit.set_stall_evaluations(100001);
  EXPECT_EQ(on_stall().size(), 1u);
}

TEST(RequestValidation, BatchRules) {
  v1::EvaluateConditionsRequest request = test::ExampleBatch(3);
  EXPECT_TRUE(ValidateBatchRequest(request, 10).empty());
  FieldViolations v = ValidateBatchRequest(request, 2);
  ASSERT_EQ(v.size(), 1u);
  EXPECT_EQ(v[0].field, "conditions");
  EXPECT_NE(v[0].description.find("at most 2"), std::string::npos);
  request.mutable_conditions(2)->set_id("c0");
  v = ValidateBatchRequest(request, 10);
  ASSERT_EQ(v.size(), 1u);
  EXPECT_EQ(v[0].field, "conditions[2].id");
  EXPECT_EQ(ValidateBatchRequest(v1::EvaluateConditionsRequest(), 10).size(), 1u);
  // Ids all empty are allowed (the proto says so: results are known by index); some empty is not.
  request = test::ExampleBatch(3);
  for (v1::BatchCondition& bc : *request.mutable_conditions()) bc.clear_id();
  EXPECT_TRUE(ValidateBatchRequest(request, 10).empty());
  request.mutable_conditions(1)->set_id("only-one");
  v = ValidateBatchRequest(request, 10);
  ASSERT_EQ(v.size(), 2u);
  EXPECT_EQ(v[0].field, "conditions[0].id");
  EXPECT_EQ(v[1].field, "conditions[2].id");
  EXPECT_NE(v[0].description.find("all or none"), std::string::npos) << v[0].description;
  request = test::ExampleBatch(1);
  request.mutable_options()->set_grip_force_n(-1);
  request.mutable_options()->set_posture_mode(static_cast<v1::PostureMode>(5));
  v = ValidateBatchRequest(request, 10);
  ASSERT_EQ(v.size(), 2u);
  EXPECT_EQ(v[0].field, "options.grip_force_n");
  EXPECT_EQ(v[1].field, "options.posture_mode");
}

TEST(RequestValidation, BatchConditionPaths) {
  v1::BatchCondition c = test::ExampleBatch(1).conditions(0);
  c.mutable_condition()->mutable_contacts(1)->mutable_normal()->set_z(5.0);
  c.mutable_observed()->mutable_forces_n()->RemoveLast();
  const FieldViolations v = ValidateBatchCondition(c, 3);
  ASSERT_EQ(v.size(), 2u);
  EXPECT_EQ(v[0].field, "conditions[3].condition.contacts[1].normal");
  EXPECT_EQ(v[1].field, "conditions[3].observed.forces_n");
}

// A comparison of the example batch's first n conditions (observed forces included) by
// `candidates` fixed candidates named "candidate k" padded to `name_length` characters.
v1::CompareModelsRequest Comparison(int n, int candidates, size_t name_length = 12) {
  v1::CompareModelsRequest request;
  const v1::EvaluateConditionsRequest batch = test::ExampleBatch(n);
  *request.mutable_conditions() = batch.conditions();
  for (int k = 0; k < candidates; ++k) {
    std::string name = "candidate " + std::to_string(k);
    name.resize(std::max(name.size(), name_length), '.');
    request.add_candidates()->set_name(name);
  }
  return request;
}

std::vector<std::string> ComparisonFields(const v1::CompareModelsRequest& request,
                                          int max_conditions = 10000) {
  std::vector<std::string> fields;
  for (const FieldViolation& v : ValidateCompareModelsRequest(request, max_conditions))
    fields.push_back(v.field);
  return fields;
}

TEST(RequestValidation, ACompareModelsRequestsWorkAndResponseAreBounded) {
  EXPECT_TRUE(ComparisonFields(Comparison(8, 3)).empty());
  // k-fold with the default 5 folds needs 5 conditions.
  v1::CompareModelsRequest few = Comparison(3, 2);
  few.set_validation(v1::VALIDATION_SCHEME_K_FOLD);
  EXPECT_EQ(ComparisonFields(few), std::vector<std::string>{"fold_count"});
  few.set_fold_count(3);
  EXPECT_TRUE(ComparisonFields(few).empty());
  // The bootstrap's sums: 20,000 resamples x 4,000 conditions x (5 x 16 + 2 x 120) statistics.
  v1::CompareModelsRequest resampled = Comparison(4000, 16);
  resampled.set_bootstrap_samples(20000);
  EXPECT_EQ(ComparisonFields(resampled), std::vector<std::string>{"bootstrap_samples"});
  resampled.set_bootstrap_samples(1000);
  EXPECT_TRUE(ComparisonFields(resampled).empty());
  resampled.set_bootstrap_samples(20001);
  EXPECT_EQ(ComparisonFields(resampled), std::vector<std::string>{"bootstrap_samples"});
  // The response: 60 subjects of one condition each, 16 candidates of 64-character names, so a
  // table of 120 pairs per subject, is more than a 60-condition server's message limit.
  v1::CompareModelsRequest subjects = Comparison(60, 16, 64);
  for (int i = 0; i < 60; ++i) subjects.mutable_conditions(i)->set_subject("s" + std::to_string(i));
  EXPECT_EQ(ComparisonFields(subjects, 60), std::vector<std::string>{"candidates"});
  EXPECT_TRUE(ComparisonFields(subjects, 10000).empty());
  // A subject of more than 64 characters breaks a rule in every batch.
  v1::EvaluateConditionsRequest batch = test::ExampleBatch(1);
  batch.mutable_conditions(0)->set_subject(std::string(65, 's'));
  const FieldViolations violations = ValidateBatchCondition(batch.conditions(0), 0);
  ASSERT_EQ(violations.size(), 1u);
  EXPECT_EQ(violations[0].field, "conditions[0].subject");
}

}  // namespace
}  // namespace grasp::server

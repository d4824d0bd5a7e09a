// The table of models (grasp_model.h): its rows, and that validation and dispatch read it.
#include "grasp/core/models/grasp_model.h"

#include <gtest/gtest.h>

#include <cctype>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "grasp/core/grasp_error.h"
#include "grasp/core/models/predict_grasp.h"

namespace grasp::core {
namespace {

bool IsUpperSnakeCase(std::string_view key) {
  if (key.empty() || key.front() == '_' || key.back() == '_') return false;
  for (char c : key) {
    if (!(std::isupper(static_cast<unsigned char>(c)) ||
          std::isdigit(static_cast<unsigned char>(c)) || c == '_')) {
      return false;
    }
  }
  return true;
}

TEST(GraspModelTable, RowsAreInEnumOrderWithUniqueWellFormedKeys) {
  std::set<std::string_view> keys;
  std::set<std::string_view> names;
  int index = 0;
  for (const ModelDescription& m : GraspModels()) {
    EXPECT_EQ(static_cast<int>(m.model), index) << m.key;
    EXPECT_EQ(&DescribeModel(m.model), &m) << m.key;
    EXPECT_TRUE(IsUpperSnakeCase(m.key)) << m.key;
    EXPECT_TRUE(keys.insert(m.key).second) << "duplicate key " << m.key;
    EXPECT_TRUE(names.insert(m.display_name).second) << "duplicate name " << m.display_name;
    EXPECT_EQ(FindModelByKey(m.key), &m);
    EXPECT_NE(m.solve, nullptr) << m.key;
    ++index;
  }
  EXPECT_EQ(index, 4);
  EXPECT_EQ(FindModelByKey("NO_SUCH_MODEL"), nullptr);
  EXPECT_EQ(FindModelByKey("min_torque"), nullptr);  // keys are exact
}

TEST(GraspModelTable, AValueOutsideTheEnumIsRefusedNamingIt) {
  try {
    DescribeModel(static_cast<GraspModel>(17));
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("17"), std::string::npos) << e.what();
  }
}

// Expects ValidateGraspCondition to refuse `condition` on `field`, its message naming `model`.
void ExpectRefused(const GraspCondition& condition, const std::string& field,
                   const ModelDescription& model) {
  try {
    ValidateGraspCondition(condition);
    ADD_FAILURE() << model.key << ": accepted, expected a violation of " << field;
  } catch (const GraspError& e) {
    EXPECT_EQ(e.field(), field) << model.key;
    EXPECT_NE(std::string(e.what()).find(model.display_name), std::string::npos) << e.what();
  }
}

// Validation reads the table: every model that needs a grip force is refused without one, naming
// its display name; every model that does not support soft fingers refuses them.
TEST(GraspModelTable, ValidationFollowsEachRow) {
  for (const ModelDescription& m : GraspModels()) {
    GraspCondition condition;
    condition.model = m.model;
    if (m.needs_grip_force) {
      ExpectRefused(condition, "grip_force", m);
    } else {
      EXPECT_NO_THROW(ValidateGraspCondition(condition)) << m.key;
    }
    condition.grip_force_n = 5.0;
    condition.contacts[0].model = ContactModel::kSoftFinger;
    condition.contacts[0].torsional_friction_m = 0.005;
    if (m.supports_soft_fingers) {
      EXPECT_NO_THROW(ValidateGraspCondition(condition)) << m.key;
    } else {
      ExpectRefused(condition, "model", m);
    }
  }
}

// Dispatch reads the table: each model's prediction says which model made it, the four models
// give four different force sets at one condition (two rows sharing a solve function would not),
// and the stability options are checked only for the models that read them.
TEST(GraspModelTable, EachModelPredictsAsItself) {
  std::vector<ContactForces> forces;
  for (const ModelDescription& m : GraspModels()) {
    GraspCondition condition;
    condition.model = m.model;
    condition.grip_force_n = 5.0;
    condition.w_ext << 0.0, 0.0, -2.0, 0.0, 0.0, 0.0;  // a 2 N object
    condition.stability.margin_rad = 0.3;
    condition.stability.weight_nm_per_rad = 0.05;
    const Prediction p = PredictGrasp(condition);
    for (std::size_t k = 0; k < forces.size(); ++k) {
      EXPECT_GT((p.solution.forces - forces[k]).norm(), 1e-3)
          << m.key << " gives row " << k << "'s forces";
    }
    forces.push_back(p.solution.forces);
    EXPECT_EQ(p.model, m.model) << m.key;
    EXPECT_EQ(p.solution.status, SolverStatus::kConverged)
        << m.key << ": " << p.solution.solver_message;
    EXPECT_NEAR(p.solution.grip_force_n, 5.0, 1e-6) << m.key;
    condition.stability.margin_rad = -1.0;
    if (m.uses_stability_options) {
      EXPECT_THROW(ValidateGraspCondition(condition), GraspError) << m.key;
    } else {
      EXPECT_NO_THROW(ValidateGraspCondition(condition)) << m.key;
    }
  }
}

}  // namespace
}  // namespace grasp::core

#include "grasp/core/statics/contact.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "grasp/core/grasp_error.h"
#include "grasp/core/hand/default_hand.h"

namespace grasp::core {
namespace {

std::string FieldOf(const TripodContacts& contacts) {
  try {
    ValidateContacts(contacts);
  } catch (const GraspError& e) {
    return e.field();
  }
  return "";
}

TEST(Contact, ExampleContactsAreValid) { EXPECT_EQ(FieldOf(ExampleContacts()), ""); }

TEST(Contact, EachRuleNamesItsField) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  TripodContacts c = ExampleContacts();
  c[1].p_OC.x() = nan;
  EXPECT_EQ(FieldOf(c), "contacts[1].position_m");
  c = ExampleContacts();
  c[2].n_O = Vector3::Zero();
  EXPECT_EQ(FieldOf(c), "contacts[2].normal");
  c = ExampleContacts();
  c[0].n_O = Vector3(0.0, 2.0, 0.0);
  EXPECT_EQ(FieldOf(c), "contacts[0].normal");
  c = ExampleContacts();
  c[0].n_O = Vector3(std::numeric_limits<double>::infinity(), 0, 0);
  EXPECT_EQ(FieldOf(c), "contacts[0].normal");
  c = ExampleContacts();
  c[2].friction_coefficient = 0.0;
  EXPECT_EQ(FieldOf(c), "contacts[2].friction_coefficient");
  c[2].friction_coefficient = -0.5;
  EXPECT_EQ(FieldOf(c), "contacts[2].friction_coefficient");
}

TEST(Contact, MessageCarriesTheOffendingValue) {
  TripodContacts c = ExampleContacts();
  c[1].friction_coefficient = -0.25;
  try {
    ValidateContacts(c);
    FAIL();
  } catch (const GraspError& e) {
    EXPECT_NE(std::string(e.what()).find("-0.25"), std::string::npos) << e.what();
  }
}

TEST(Contact, HardFingerTransmitsThreeComponents) {
  EXPECT_EQ(WrenchDimension(ContactModel::kHardFinger), 3);
}

}  // namespace
}  // namespace grasp::core

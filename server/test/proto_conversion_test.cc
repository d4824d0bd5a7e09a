// The conversion of core results to the wire: what is undefined stays unset.
#include "server/proto_conversion.h"

#include <google/protobuf/descriptor.h>
#include <gtest/gtest.h>

#include "grasp/core/models/predict_grasp.h"

namespace grasp::server {
namespace {

TEST(ProtoConversion, AZeroForceLeavesItsFrictionAngleMarginUnset) {
  // No load and no grip force: the minimum-torque forces are zero, so no finger has a margin.
  core::GraspCondition condition;
  const core::Prediction zero = core::PredictGrasp(condition);
  v1::Prediction out;
  ToProto(zero, {}, &out);
  ASSERT_EQ(out.fingers_size(), 3);
  for (const v1::FingerPrediction& f : out.fingers()) {
    EXPECT_FALSE(f.constraints().has_friction_angle_margin_rad());
    EXPECT_FALSE(f.constraints().unilateral_holds());
  }
  EXPECT_FALSE(out.stable());
  // With a grip force every finger pushes: the margins are set and are the core's.
  condition.grip_force_n = 5.0;
  const core::Prediction gripped = core::PredictGrasp(condition);
  out.Clear();
  ToProto(gripped, {}, &out);
  for (int i = 0; i < 3; ++i) {
    ASSERT_TRUE(out.fingers(i).constraints().has_friction_angle_margin_rad());
    EXPECT_EQ(out.fingers(i).constraints().friction_angle_margin_rad(),
              gripped.solution.constraints[i].friction_angle_margin_rad.value());
  }
}

// The wire mapping of models is derived from the core's table by key: every core model has the
// wire value "MODEL_" + key, and every wire value but MODEL_UNSPECIFIED has a core model. A model
// added to one side only fails here.
TEST(ProtoConversion, EveryModelHasAWireValueAndBack) {
  for (const core::ModelDescription& m : core::GraspModels()) {
    const v1::Model wire = ToProto(m.model);
    EXPECT_NE(wire, v1::MODEL_UNSPECIFIED) << m.key << " has no proto enum value";
    EXPECT_EQ(v1::Model_Name(wire), "MODEL_" + std::string(m.key));
    EXPECT_EQ(FindCoreModel(wire), m.model) << m.key;
    EXPECT_EQ(ToCore(wire, core::GraspModel::kVirtualFinger), m.model) << m.key;
  }
  const google::protobuf::EnumDescriptor* descriptor = v1::Model_descriptor();
  for (int i = 0; i < descriptor->value_count(); ++i) {
    const auto wire = static_cast<v1::Model>(descriptor->value(i)->number());
    if (wire == v1::MODEL_UNSPECIFIED) continue;
    EXPECT_TRUE(FindCoreModel(wire).has_value()) << v1::Model_Name(wire) << " has no core model";
  }
  EXPECT_FALSE(FindCoreModel(v1::MODEL_UNSPECIFIED).has_value());
  EXPECT_EQ(ToCore(v1::MODEL_UNSPECIFIED, core::GraspModel::kStableMinTorque),
            core::GraspModel::kStableMinTorque);
  EXPECT_FALSE(FindCoreModel(static_cast<v1::Model>(99)).has_value());
}

}  // namespace
}  // namespace grasp::server

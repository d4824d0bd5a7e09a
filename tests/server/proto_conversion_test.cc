// The conversion of core results to the wire: what is undefined stays unset.
#include <gtest/gtest.h>

#include "grasp/core/predict_grasp.h"
#include "server/proto_conversion.h"

namespace grasp::server {
namespace {

TEST(ProtoConversion, AZeroForceLeavesItsFrictionAngleMarginUnset) {
  // No load and no grip force: the minimum-torque forces are zero, so no finger has a margin.
  GraspCondition condition;
  const Prediction zero = PredictGrasp(condition);
  v1::Prediction out;
  ToProto(zero, false, &out);
  ASSERT_EQ(out.fingers_size(), 3);
  for (const v1::FingerPrediction& f : out.fingers()) {
    EXPECT_FALSE(f.constraints().has_friction_angle_margin_rad());
    EXPECT_FALSE(f.constraints().unilateral_holds());
  }
  EXPECT_FALSE(out.stable());
  // With a grip force every finger pushes: the margins are set and are the core's.
  condition.grip_force_n = 5.0;
  const Prediction gripped = PredictGrasp(condition);
  out.Clear();
  ToProto(gripped, false, &out);
  for (int i = 0; i < 3; ++i) {
    ASSERT_TRUE(out.fingers(i).constraints().has_friction_angle_margin_rad());
    EXPECT_EQ(out.fingers(i).constraints().friction_angle_margin_rad(),
              gripped.solution.constraints[i].friction_angle_margin_rad.value());
  }
}

}  // namespace
}  // namespace grasp::server

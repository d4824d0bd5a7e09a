#include "grasp/core/grip_force_sweep.h"

#include <gtest/gtest.h>

#include "grasp/core/external_wrench.h"
#include "grasp/core/grasp_error.h"

namespace grasp {
namespace {

TEST(SweepGripForce, EachPredictionIsThePredictionAtThatGripForce) {
  GraspCondition condition;
  condition.weights = PresetWeights(WeightPreset::kHeuristic);
  condition.w_ext = GravityWrench(2.0);
  const std::vector<double> grips = {1.0, 5.0, 20.0};
  const std::vector<Prediction> sweep = SweepGripForce(condition, grips);
  ASSERT_EQ(sweep.size(), grips.size());
  for (size_t i = 0; i < grips.size(); ++i) {
    GraspCondition single = condition;
    single.grip_force_n = grips[i];
    const Prediction expected = PredictGrasp(single);
    EXPECT_EQ(sweep[i].solution.forces, expected.solution.forces) << grips[i];
    EXPECT_EQ(sweep[i].posture.q, expected.posture.q);
    EXPECT_NEAR(sweep[i].solution.grip_force_n, grips[i], 1e-9);
  }
}

TEST(SweepGripForce, BadGripForcesAreNamedByTheirIndex) {
  const GraspCondition condition;
  try {
    (void)SweepGripForce(condition, {2.0, -1.0});
    FAIL();
  } catch (const GraspError& e) {
    EXPECT_EQ(e.field(), "grip_forces_n[1]");
  }
  EXPECT_THROW((void)SweepGripForce(condition, {}), GraspError);
}

}  // namespace
}  // namespace grasp

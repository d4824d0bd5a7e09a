#include "grasp/core/models/joint_weights.h"

#include <gtest/gtest.h>

#include "grasp/core/grasp_error.h"

namespace grasp::core {
namespace {

TEST(JointWeights, PresetsEqualTableTwo) {
  // Table 2 of the paper, columns thumb, index, middle; rows DoF 1..4.
  const double kb[4][3] = {{0.3, 7.3, 7.3}, {0.7, 0.5, 0.5}, {0.7, 1.0, 1.0}, {3.1, 5.2, 5.2}};
  const double kh[4][3] = {{0.1, 4.0, 4.0}, {0.1, 1.0, 1.0}, {0.5, 2.0, 2.0}, {1.0, 3.0, 3.0}};
  const JointWeights b = PresetWeights(WeightPreset::kBiomechanical);
  const JointWeights h = PresetWeights(WeightPreset::kHeuristic);
  for (int finger = 0; finger < 3; ++finger) {
    for (int dof = 0; dof < 4; ++dof) {
      EXPECT_EQ(b[4 * finger + dof], kb[dof][finger]);
      EXPECT_EQ(h[4 * finger + dof], kh[dof][finger]);
    }
  }
}

TEST(JointWeights, NonPositiveOrNonFiniteWeightNamesItsIndex) {
  JointWeights k = JointWeights::Ones();
  k[5] = 0.0;
  try {
    ValidateWeights(k);
    FAIL();
  } catch (const GraspError& e) {
    EXPECT_EQ(e.field(), "weights[5]");
  }
  k[5] = 1.0;
  k[11] = std::numeric_limits<double>::infinity();
  EXPECT_THROW(ValidateWeights(k), GraspError);
  EXPECT_NO_THROW(ValidateWeights(PresetWeights(WeightPreset::kHeuristic)));
}

}  // namespace
}  // namespace grasp::core

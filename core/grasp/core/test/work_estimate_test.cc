#include "grasp/core/models/work_estimate.h"

#include <gtest/gtest.h>

namespace grasp::core {
namespace {

// The estimates keep the order the benchmarks measured: a free solve is the cheapest, the
// constrained search next, soft fingers and the stability models cost several times more, and a
// focus map grows with its cells.
TEST(WorkEstimate, CostsFollowTheMeasuredOrder) {
  const double free_s = EstimatedSolveSeconds({GraspModel::kMinimumTorque, 0, false});
  const double constrained_s = EstimatedSolveSeconds({GraspModel::kMinimumTorque, 0, true});
  EXPECT_GT(free_s, 0.0);
  EXPECT_LT(free_s, constrained_s);
  double previous = constrained_s;
  for (int soft = 1; soft <= 3; ++soft) {
    const double s = EstimatedSolveSeconds({GraspModel::kMinimumTorque, soft, true});
    EXPECT_GT(s, previous) << soft << " soft fingers";
    previous = s;
  }
  EXPECT_GT(EstimatedSolveSeconds({GraspModel::kStableMinTorque, 0, true}), 5 * constrained_s);
  EXPECT_GT(EstimatedSolveSeconds({GraspModel::kTorqueStabilityTradeoff, 0, true}),
            5 * constrained_s);
  EXPECT_GE(EstimatedSolveSeconds({GraspModel::kVirtualFinger, 0, true}), constrained_s);
  EXPECT_DOUBLE_EQ(EstimatedFocusMapSeconds(1000000), 100 * EstimatedFocusMapSeconds(10000));
  EXPECT_EQ(EstimatedFocusMapSeconds(-5), 0.0);
}

}  // namespace
}  // namespace grasp::core

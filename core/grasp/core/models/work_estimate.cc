#include "grasp/core/models/work_estimate.h"

#include <algorithm>

namespace grasp::core {

double EstimatedSolveSeconds(const SolveShape& shape) {
  // docs/performance.md, upper ends of the measured ranges (release build).
  switch (shape.model) {
    case GraspModel::kStableMinTorque:
    case GraspModel::kTorqueStabilityTradeoff:
      return 480e-6;
    case GraspModel::kVirtualFinger:
      return 59e-6;
    case GraspModel::kMinimumTorque:
      break;
  }
  switch (std::clamp(shape.soft_contacts, 0, 3)) {
    case 1:
      return 253e-6;
    case 2:
      return 394e-6;
    case 3:
      return 1.35e-3;
    default:
      return shape.at_grip_force ? 59e-6 : 33e-6;
  }
}

double EstimatedFocusMapSeconds(long cells) {
  return static_cast<double>(std::max(cells, 0L)) * 60e-9;
}

}  // namespace grasp::core

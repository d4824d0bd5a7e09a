#pragma once
/// @file
/// One condition predicted at several grip forces, the posture and hand Jacobian computed once:
/// how the prediction converges as the grip force grows (the paper's Fig. 8 and section 4.3).

#include <vector>

#include "grasp/core/predict_grasp.h"

namespace grasp {

/// The predictions of `condition` at each grip force in `grip_forces_n` (N; each finite and > 0),
/// in order; the condition's own grip force is ignored.
/// @throws GraspError naming "grip_forces_n" (empty list) or "grip_forces_n[i]" (a bad value), or
/// whatever PredictGrasp throws for the rest of the condition.
std::vector<Prediction> SweepGripForce(const GraspCondition& condition, const std::vector<double>& grip_forces_n);

}  // namespace grasp

#pragma once
/// @file
/// One condition predicted at several grip forces, the posture and hand Jacobian computed once:
/// how the prediction converges as the grip force grows (the paper's Fig. 8 and section 4.3).

#include <functional>
#include <optional>
#include <vector>

#include "grasp/core/models/predict_grasp.h"

namespace grasp::core {

/// The predictions of `condition` at each grip force in `grip_forces_n` (N; each finite and > 0),
/// in order; the condition's own grip force is ignored. `should_stop`, when set, is polled before
/// the posture is solved and before each grip force's solve (a constrained soft-finger solve takes
/// milliseconds, a sweep up to 1,000 of them); once it returns true the sweep stops and returns
/// nullopt.
/// @throws GraspError naming "grip_forces_n" (empty list) or "grip_forces_n[i]" (a bad value), or
/// whatever PredictGrasp throws for the rest of the condition.
std::optional<std::vector<Prediction>> SweepGripForce(
    const GraspCondition& condition, const std::vector<double>& grip_forces_n,
    const std::function<bool()>& should_stop = {});

}  // namespace grasp::core

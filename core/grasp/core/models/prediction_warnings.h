#pragma once
/// @file
/// The warnings a prediction carries about its result (warning.h): no load, an undefined force
/// focus, a posture at a joint limit. Found in one place, PredictGraspWithJacobian, for every
/// model.

#include "grasp/core/hand/hand_model.h"
#include "grasp/core/models/predict_grasp.h"
#include "grasp/core/warning.h"

namespace grasp::core {

/// A joint closer than this to a limit (rad) is at it.
inline constexpr double kJointLimitToleranceRad = 1e-6;

/// Appends to `out` what the reader of `prediction`, made for `condition`, should know:
/// kNoLoad when the condition has no external wrench and no grip force; kFocusUndefined when the
/// focus is undefined (and there is a load); kPostureAtJointLimit for each joint of the posture at
/// or beyond a limit of `condition.hand`, named "posture.joint_angles_rad[k]" (k 0..11).
void AppendPredictionWarnings(const GraspCondition& condition, const Prediction& prediction,
                              Warnings* out);

}  // namespace grasp::core

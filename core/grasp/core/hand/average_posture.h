#pragma once
/// @file
/// The paper's average posture (4.1): one posture for a whole experiment, from inverse kinematics
/// at the mean palm pose and mean thumb IP angle for the mean contact positions, and its hand
/// Jacobian J_av used for every condition.

#include <optional>
#include <string>
#include <vector>

#include "grasp/core/models/predict_grasp.h"

namespace grasp::core {

struct AveragePosture {
  /// The posture; unset when no condition takes part or inverse kinematics failed.
  std::optional<HandPosture> posture;
  /// J_av (9x12) at that posture and the mean contacts.
  HandJacobian J{HandJacobian::Zero()};
  /// Why there is no posture, when inverse kinematics failed.
  std::string error;
};

/// The average over `conditions` (those that take part; the default hand; quaternions averaged in
/// one hemisphere). None: no posture. Never throws for an unreachable mean: `error` says why.
AveragePosture ComputeAveragePosture(const std::vector<const GraspCondition*>& conditions);

}  // namespace grasp::core

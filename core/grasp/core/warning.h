#pragma once
/// @file
/// Warnings: what the reader of a prediction should know that is not an error (an input that was
/// corrected, a result that is what the model says but easy to misread).

#include <string>
#include <vector>

namespace grasp::core {

enum class WarningReason {
  /// No external wrench and no grip force: by the model every contact force is zero.
  kNoLoad,
  /// A contact normal within kNormalisableNormalTolerance of unit length was made unit.
  kNormalNormalised,
  /// The force focus is undefined (ForceFocus::defined false).
  kFocusUndefined,
  /// A joint of the posture used is at (within kJointLimitToleranceRad) or beyond a limit.
  kPostureAtJointLimit,
};

struct Warning {
  WarningReason reason{WarningReason::kNoLoad};
  /// The field it concerns, relative to the condition (e.g. "contacts[1].normal"); may be empty.
  std::string field;
  /// For humans: what happened, with the values.
  std::string message;
};

/// Warnings in the order found.
using Warnings = std::vector<Warning>;

}  // namespace grasp::core

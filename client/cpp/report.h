#pragma once
/// @file
/// Readable text for predictions and batch results (the CLI's default output).

#include <string>

#include "grasp/v1/grasp_service.pb.h"

namespace grasp::client {

/// Forces per finger with their constraint report, focus, grip force, cost, stability, torques, and
/// a line per warning.
std::string FormatPrediction(const v1::Prediction& prediction);

/// Counts, how many conditions carry warnings (by reason), and the angular-error table (degrees);
/// one row per condition when `per_condition`, each followed by its warnings.
/// A mean or SD the response leaves unset (no observed forces to compare with) prints as "-".
std::string FormatBatch(const v1::EvaluateConditionsResponse& response, bool per_condition);

/// The exit code of a batch in which some conditions failed (each alone; the others have results):
/// distinct from a failed call (1), usage (2) and unreadable input (3).
inline constexpr int kExitSomeConditionsFailed = 4;

/// The exit code of an evaluated batch: kExitSomeConditionsFailed when any condition failed and
/// `allow_partial` is false (then one line on stderr says how many failed), else 0.
int BatchExitCode(const v1::EvaluateConditionsResponse& response, bool allow_partial);

}  // namespace grasp::client

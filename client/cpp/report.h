#pragma once
/// @file
/// Readable text for predictions and batch results (the CLI's default output).

#include <string>

#include "grasp/v1/grasp_service.pb.h"

namespace grasp::client {

/// Forces per finger with their constraint report, focus, grip force, cost, stability, torques.
std::string FormatPrediction(const v1::Prediction& prediction);

/// Counts and the angular-error table (degrees); one row per condition when `per_condition`.
std::string FormatBatch(const v1::EvaluateConditionsResponse& response, bool per_condition);

}  // namespace grasp::client

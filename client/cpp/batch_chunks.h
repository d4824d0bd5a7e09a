#pragma once
/// @file
/// Splitting a batch into chunks and merging the chunks' results back, with the summaries
/// recomputed over the whole batch exactly as the server computes them (not averaged averages).
/// Pure functions on grasp.v1 messages.

#include <vector>

#include "grasp/v1/grasp_service.pb.h"

namespace grasp::client {

/// Cuts `request` into requests of at most `chunk_size` conditions (>= 1), each with the same
/// options, in order.
std::vector<v1::EvaluateConditionsRequest> SplitBatch(const v1::EvaluateConditionsRequest& request,
                                                      int chunk_size);

/// Concatenates the chunks' results in order and recomputes the summary over all of them.
v1::EvaluateConditionsResponse MergeResponses(const std::vector<v1::EvaluateConditionsResponse>& chunks);

/// The summary of a set of results: per-finger and pooled mean and sample standard deviation of
/// the angular errors (Welford's method in result order, as the server), solved, stable, failed.
v1::BatchSummary SummariseResults(const google::protobuf::RepeatedPtrField<v1::ConditionResult>& results);

}  // namespace grasp::client

#pragma once
/// @file
/// Evaluates an experiment batch: each condition validated and converted here, then the core's
/// EvaluateExperiment (grasp/core/experiment/experiment.h: the average posture, the predictions on
/// the pool, angular errors and summaries), and its outcomes converted back. No gRPC here: a
/// request message in, a response message out, so that the results are testable without a server.

#include <functional>

#include "grasp/v1/grasp_service.pb.h"
#include "server/thread_pool.h"

namespace grasp::server {

struct BatchOutcome {
  v1::EvaluateConditionsResponse response;
  /// `stop` returned true before every condition was solved.
  bool stopped{false};
  /// Conditions solved (status OK).
  int solved{0};
};

/// Evaluates a batch whose batch-level rules hold (ValidateBatchRequest). Each condition is
/// validated on its own; a bad one gets its own status. Results are in request order and do not
/// depend on the number of threads. `stop` is polled before each condition.
BatchOutcome EvaluateBatch(const v1::EvaluateConditionsRequest& request, ThreadPool& pool,
                           const std::function<bool()>& stop);

}  // namespace grasp::server

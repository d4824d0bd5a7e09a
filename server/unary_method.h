#pragma once
/// @file
/// What one unary RPC of grasp.v1 does, described for the one handler shape of GraspServiceImpl
/// (grasp_service.cc): authenticate, admit, validate, run the domain call, finish with metrics
/// and a log line. A new RPC is a new UnaryMethod, not a new copy of that sequence.

#include <functional>

#include "server/field_violation.h"

namespace grasp::server {

/// What a domain call reports back to the handler.
struct MethodOutcome {
  /// Units (conditions, grip forces) solved, for the metrics.
  int solved{0};
  /// The call's stop fired before the work was done; the response is then not sent.
  bool stopped{false};
};

template <typename Request, typename Response>
struct UnaryMethod {
  /// The RPC's name, in metrics and logs ("PredictGrasp").
  const char* name;
  /// The work it claims from admission control, in conditions (>= 1).
  std::function<long(const Request&)> units;
  /// For work on the pool: the CPU seconds it is estimated to take
  /// (grasp/core/models/work_estimate.h), for the pool's backlog. Unused (may be empty) when
  /// !on_pool.
  std::function<double(const Request&)> estimated_seconds;
  /// Every rule the request breaks, each with its field path from the request's root.
  std::function<FieldViolations(const Request&)> validate;
  /// Where the core's input sits in the request: the field of a GraspError thrown by the domain
  /// call is given below it ("condition" for a PredictGraspRequest, "" where the core names the
  /// whole path itself).
  const char* core_field_prefix;
  /// What the work is, for "deadline expired before <done_what>".
  const char* done_what;
  /// True for work that may take long (batches, sweeps, fits): it runs on the pool, off gRPC's
  /// callback threads, with its request and response on the heap (`run` may Swap its own
  /// response in without a copy). False runs it on the callback thread, with the request and
  /// response on the call's arena (short_call_arena.h): there a Swap with a heap message would
  /// copy it.
  bool on_pool;
  /// The domain call: converts the request, calls the core, converts the result into `response`.
  /// Polls `stop` (true: the call is cancelled or past its deadline, CallStop) where it can take
  /// long. May throw GraspError for input the core refuses.
  std::function<MethodOutcome(const Request&, Response*, const std::function<bool()>&)> run;
};

}  // namespace grasp::server

#pragma once
/// @file
/// A FitWeights request in, its response out: conditions and observed forces converted, the
/// core's MakeWeightFitSamples (grasp/core/experiment/experiment.h: postures solved once, per
/// condition on the pool or the batch's average posture) and FitWeights (its evaluations on the
/// pool) called, the core's indexed errors mapped to request field paths. No gRPC here.

#include <functional>

#include "grasp/v1/grasp_service.pb.h"
#include "server/thread_pool.h"

namespace grasp::server {

struct FitOutcome {
  v1::FitWeightsResponse response;
  /// `stop` returned true before the fit finished; the response is then incomplete.
  bool stopped{false};
};

/// Fits K for a request that satisfies ValidateFitWeightsRequest. `stop` is polled before each
/// posture and each evaluation.
/// @throws GraspError with the full field path (for example "conditions[3].condition.contacts[0]")
/// when a condition cannot be solved (a contact out of reach, a degenerate layout).
FitOutcome FitWeightsFromRequest(const v1::FitWeightsRequest& request, ThreadPool& pool,
                                 const std::function<bool()>& stop);

}  // namespace grasp::server

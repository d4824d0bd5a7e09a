#pragma once
/// @file
/// The grasp.v1.GraspService handlers (callback API): validate, convert, solve, convert back. The
/// one place where exceptions become status codes.

#include <string>

#include <grpcpp/grpcpp.h>

#include "grasp/v1/grasp_service.grpc.pb.h"
#include "server/admission_control.h"
#include "server/service_metrics.h"
#include "server/thread_pool.h"

namespace grasp::server {

class GraspServiceImpl final : public v1::GraspService::CallbackService {
 public:
  struct Options {
    /// Largest accepted batch, conditions.
    int max_batch{10000};
    /// When not empty, every grasp.v1 call must carry "authorization: Bearer <auth_token>".
    std::string auth_token;
    /// Conditions admitted at once over all calls (a prediction or a focus map counts 1, a batch
    /// its size); calls beyond get RESOURCE_EXHAUSTED at once.
    long max_in_flight{20000};
  };

  /// Trailing metadata key on a RESOURCE_EXHAUSTED refusal for being busy: a hint, in ms, of
  /// how long to wait before retrying. Clients retry only refusals that carry it (gRPC's own
  /// RESOURCE_EXHAUSTED, for a message too large, is not worth retrying).
  static constexpr const char* kRetryAfterKey = "grasp-retry-after-ms";

  /// @param pool solves batches; must outlive the server.
  /// @param metrics may be null.
  GraspServiceImpl(Options options, ThreadPool& pool, ServiceMetrics* metrics);

  grpc::ServerUnaryReactor* PredictGrasp(grpc::CallbackServerContext* context,
                                         const v1::PredictGraspRequest* request,
                                         v1::PredictGraspResponse* response) override;

  grpc::ServerUnaryReactor* EvaluateConditions(grpc::CallbackServerContext* context,
                                               const v1::EvaluateConditionsRequest* request,
                                               v1::EvaluateConditionsResponse* response) override;

  grpc::ServerUnaryReactor* SweepGripForce(grpc::CallbackServerContext* context,
                                           const v1::SweepGripForceRequest* request,
                                           v1::SweepGripForceResponse* response) override;

  grpc::ServerUnaryReactor* FitWeights(grpc::CallbackServerContext* context,
                                       const v1::FitWeightsRequest* request,
                                       v1::FitWeightsResponse* response) override;

  grpc::ServerUnaryReactor* ComputeValidFocusMap(grpc::CallbackServerContext* context,
                                                 const v1::ComputeValidFocusMapRequest* request,
                                                 v1::ComputeValidFocusMapResponse* response) override;

 private:
  // Finishes the call with UNAUTHENTICATED and returns true when its token is wrong or missing.
  bool RejectUnauthenticated(grpc::CallbackServerContext* context, grpc::ServerUnaryReactor* reactor,
                             const char* method, double started_s);
  void Finish(grpc::ServerUnaryReactor* reactor, const char* method, int conditions,
              int solved, double started_s, const grpc::Status& status);
  // A ticket for `units` conditions, or nullopt after finishing the call with RESOURCE_EXHAUSTED.
  std::optional<AdmissionControl::Ticket> Admit(grpc::CallbackServerContext* context,
                                                grpc::ServerUnaryReactor* reactor, const char* method,
                                                int units, double started_s);

  Options options_;
  ThreadPool& pool_;
  ServiceMetrics* metrics_;
  AdmissionControl admission_;
};

}  // namespace grasp::server

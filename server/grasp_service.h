#pragma once
/// @file
/// The grasp.v1.GraspService handlers (callback API): validate, convert, solve, convert back. The
/// one place where exceptions become status codes.

#include <string>

#include <grpcpp/grpcpp.h>

#include "grasp/v1/grasp_service.grpc.pb.h"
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
  };

  /// @param pool solves batches; must outlive the server.
  /// @param metrics may be null.
  GraspServiceImpl(Options options, ThreadPool& pool, ServiceMetrics* metrics);

  grpc::ServerUnaryReactor* PredictGrasp(grpc::CallbackServerContext* context,
                                         const v1::PredictGraspRequest* request,
                                         v1::PredictGraspResponse* response) override;

  grpc::ServerUnaryReactor* EvaluateConditions(grpc::CallbackServerContext* context,
                                               const v1::EvaluateConditionsRequest* request,
                                               v1::EvaluateConditionsResponse* response) override;

  grpc::ServerUnaryReactor* ComputeValidFocusMap(grpc::CallbackServerContext* context,
                                                 const v1::ComputeValidFocusMapRequest* request,
                                                 v1::ComputeValidFocusMapResponse* response) override;

 private:
  // Finishes the call with UNAUTHENTICATED and returns true when its token is wrong or missing.
  bool RejectUnauthenticated(grpc::CallbackServerContext* context, grpc::ServerUnaryReactor* reactor,
                             const char* method, double started_s);
  void Finish(grpc::ServerUnaryReactor* reactor, const char* method, int conditions,
              int solved, double started_s, const grpc::Status& status);

  Options options_;
  ThreadPool& pool_;
  ServiceMetrics* metrics_;
};

}  // namespace grasp::server

#pragma once
/// @file
/// grasp.v1.GraspService in process, without gRPC's transport: a serialised request in, the status
/// and the serialised response out, through the very UnaryMethods the server serves
/// (unary_methods.h): the same parsing, validation, core calls and conversion. Behind the Python
/// client's LocalEngine (client/python/engine_module.cc). Not the server's: no authentication,
/// admission, backlog, deadline, metrics, log line or send limit (a caller in process has none).

#include <string>
#include <string_view>

#include "grasp/v1/grasp_service.pb.h"
#include "server/server_config.h"
#include "server/thread_pool.h"
#include "server/unary_methods.h"

namespace grasp::server {

/// What a call answered: the gRPC status (code, message, and the binary details a server sends as
/// grpc-status-details-bin) and, when the code is 0 (OK), the serialised response.
struct LocalAnswer {
  int code{0};
  std::string message;
  std::string details;
  std::string response;
};

class LocalEngine {
 public:
  /// @param threads the pool's workers for batches and fits; <= 0: one per hardware thread.
  /// @param max_batch the largest batch or fit accepted, conditions (grasp-server's default).
  explicit LocalEngine(int threads = 0, int max_batch = ServerConfig{}.max_batch);

  /// Runs grasp.v1.GraspService's `method` ("PredictGrasp", "EvaluateConditions",
  /// "SweepGripForce", "FitWeights", "ComputeValidFocusMap") on `request` (the request message's
  /// bytes). An unknown method is UNIMPLEMENTED, bytes that do not parse INVALID_ARGUMENT, as from
  /// the server. Thread-safe: calls may run at once.
  LocalAnswer Call(std::string_view method, const std::string& request);

  int threads() const { return pool_.size(); }

 private:
  template <typename Request, typename Response>
  LocalAnswer Serve(const UnaryMethod<Request, Response>& method, const std::string& request_bytes);

  ThreadPool pool_;
  const GraspMethods methods_;
};

}  // namespace grasp::server

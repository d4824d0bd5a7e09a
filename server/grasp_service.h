#pragma once
/// @file
/// The grasp.v1.GraspService handlers (callback API). Each RPC is a UnaryMethod (what it claims,
/// validates and runs) served by one handler shape: the one place where authentication,
/// admission, metrics and call logs happen and where exceptions become status codes.

#include <grpcpp/grpcpp.h>

#include <chrono>
#include <deque>
#include <map>
#include <string>

#include "grasp/v1/grasp_service.grpc.pb.h"
#include "server/admission_control.h"
#include "server/error_status.h"
#include "server/pool_backlog.h"
#include "server/service_metrics.h"
#include "server/thread_pool.h"
#include "server/unary_methods.h"
namespace grasp::server {

// The methods of grasp.v1.GraspService, unary on the wire, are registered here as streams of raw
// bytes: gRPC then hands the handler the call on its metadata alone, before it reads the request.
// So an unauthenticated call is refused without its body ever being read (a unary method's
// message is read in full before any handler runs), and the handler parses the request itself:
// bytes that do not parse get INVALID_ARGUMENT (gRPC 1.51's callback API answers them
// UNIMPLEMENTED on its own, with no details). Clients see ordinary unary RPCs.
class GraspServiceImpl final : public grpc::Service {
 public:
  struct Options {
    /// Largest accepted batch, conditions.
    int max_batch{10000};
    /// When not empty, every grasp.v1 call must carry "authorization: Bearer <auth_token>".
    std::string auth_token;
    /// Conditions admitted at once over all calls (a prediction or a focus map counts 1, a batch
    /// its size); calls beyond get RESOURCE_EXHAUSTED at once.
    long max_in_flight{20000};
    /// Longest a call for the pool may wait before it starts, s (estimated from the work ahead of
    /// it, PoolBacklog); one that would wait longer, or past its deadline, is refused at once as
    /// busy.
    double max_queue_wait_s{2.0};
  };

  /// Trailing metadata key on a RESOURCE_EXHAUSTED refusal for being busy: a hint, in ms, of
  /// how long to wait before retrying. Clients retry only refusals that carry it (gRPC's own
  /// RESOURCE_EXHAUSTED, for a message too large, is not worth retrying).
  static constexpr const char* kRetryAfterKey = "grasp-retry-after-ms";
  /// The same hint under gRPC's own name (gRFC A6), which gRPC's built-in retries honour.
  static constexpr const char* kRetryPushbackKey = "grpc-retry-pushback-ms";
  /// How long a busy refusal asks the client to wait (both trailers and the RetryInfo detail).
  static constexpr std::chrono::milliseconds kBusyRetryDelay{100};

  /// @param pool solves batches; must outlive the server.
  /// @param metrics may be null.
  GraspServiceImpl(Options options, ThreadPool& pool, ServiceMetrics* metrics);

 private:
  class Call;

  // Registers `method` under /grasp.v1.GraspService/<name>.
  template <typename Request, typename Response>
  void AddUnaryMethod(const UnaryMethod<Request, Response>& method);
  // The one handler shape: authenticate (on the metadata alone), read and parse the request,
  // validate, admit, run `method` (on the pool or here), serialise, finish. Every RPC is this with
  // its own UnaryMethod.
  template <typename Request, typename Response>
  Call* Start(const UnaryMethod<Request, Response>& method, grpc::CallbackServerContext* context);
  template <typename Request, typename Response>
  void Serve(const UnaryMethod<Request, Response>& method, Call* call);
  // OK, or RESOURCE_EXHAUSTED (reason RESPONSE_TOO_LARGE) when a response of `bytes` would pass
  // the send limit (MaxMessageBytes(max_batch)).
  grpc::Status CheckResponseSize(size_t bytes) const;
  // Finishes `call` with RESOURCE_EXHAUSTED, reason SERVER_BUSY, the retry hint (RetryInfo and
  // both trailers) and `why`.
  void RefuseBusy(Call* call, const std::string& why,
                  const std::map<std::string, std::string>& metadata);
  // Records the call's metrics and log line, then finishes it with `status` (and, when OK, the
  // serialised response).
  void Finish(Call* call, const grpc::Status& status, int solved);

  Options options_;
  ThreadPool& pool_;
  ServiceMetrics* metrics_;
  AdmissionControl admission_;
  PoolBacklog backlog_;
  const GraspMethods methods_;
  // "/grasp.v1.GraspService/<name>" of each method, for gRPC (which keeps the pointer): a deque
  // never moves its strings.
  std::deque<std::string> method_paths_;
};

}  // namespace grasp::server

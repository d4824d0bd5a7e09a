#pragma once
/// @file
/// A client of grasp.v1.GraspService: deadlines, retries of UNAVAILABLE with exponential backoff,
/// TLS, and batches split into chunks sent several at a time and merged back in input order.

#include <chrono>
#include <functional>
#include <memory>
#include <string>

#include <grpcpp/grpcpp.h>

#include "grasp/v1/grasp_service.grpc.pb.h"

namespace grasp::client {

struct TlsOptions {
  bool enabled{false};
  /// PEM file of the CA that signed the server's certificate; empty: the system's roots.
  std::string ca_file;
  /// PEM files of the client's own certificate and key, for mutual TLS; both or neither.
  std::string cert_file;
  std::string key_file;
};

struct ClientOptions {
  /// Server address, host:port or any gRPC target (dns:///name:port).
  std::string address{"127.0.0.1:50051"};
  /// Deadline of each call.
  std::chrono::milliseconds deadline{std::chrono::seconds(60)};
  /// Attempts per call, the first included, while the server answers UNAVAILABLE.
  int max_attempts{5};
  /// Wait before the first retry; doubles each time.
  std::chrono::milliseconds initial_backoff{std::chrono::milliseconds(100)};
  /// Conditions per EvaluateConditions call.
  int chunk_size{1000};
  /// Chunks in flight at once.
  int max_in_flight{4};
  TlsOptions tls;
  /// When not empty, sent as "authorization: Bearer <token>" on every call.
  std::string bearer_token;
};

/// Called after each chunk with (chunks done, chunks in all).
using ProgressCallback = std::function<void(int, int)>;

class GraspClient {
 public:
  /// @throws std::runtime_error when a TLS file cannot be read.
  explicit GraspClient(ClientOptions options);

  const ClientOptions& options() const { return options_; }

  grpc::Status PredictGrasp(const v1::PredictGraspRequest& request, v1::PredictGraspResponse* response);

  /// Sends the batch in chunks (ClientOptions::chunk_size, up to max_in_flight at once) and merges
  /// the results in input order with the summary recomputed over the whole batch. The first chunk
  /// that fails (after its retries) fails the call; the others are then not sent.
  grpc::Status EvaluateConditions(const v1::EvaluateConditionsRequest& request,
                                  v1::EvaluateConditionsResponse* response,
                                  const ProgressCallback& progress = {});

  /// grpc.health.v1 Check of `service` ("" for the server as a whole); `serving` is true when the
  /// answer is SERVING.
  grpc::Status CheckHealth(const std::string& service, bool* serving);

  /// Adds what every call carries (the bearer token) to a context of the caller's own.
  void PrepareContext(grpc::ClientContext* context) const;

  /// The stubs themselves, for callers that manage their own contexts (the load generator).
  v1::GraspService::Stub& stub() { return *stub_; }
  std::shared_ptr<grpc::Channel> channel() const { return channel_; }

 private:
  // Runs `call` with a fresh context per attempt, retrying UNAVAILABLE.
  grpc::Status WithRetries(const std::function<grpc::Status(grpc::ClientContext*)>& call);

  ClientOptions options_;
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<v1::GraspService::Stub> stub_;
};

/// The channel credentials for `tls`.
/// @throws std::runtime_error when a file cannot be read.
std::shared_ptr<grpc::ChannelCredentials> MakeChannelCredentials(const TlsOptions& tls);

}  // namespace grasp::client

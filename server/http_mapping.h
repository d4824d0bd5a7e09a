#pragma once
/// @file
/// The HTTP/JSON mapping of grasp.v1, written once: which path serves which RPC, how a gRPC status
/// becomes an HTTP status and a JSON error body, and how an HTTP request gives its deadline. The
/// gateway (http_gateway.h) serves it; HttpRulesYaml() prints the same routes as google.api.http
/// rules, from which grpc-gateway (or an Envoy gRPC-JSON transcoder, its protos annotated with
/// them) in front of the gRPC port serves the same paths (docs/api.md).

#include <google/protobuf/descriptor.h>
#include <grpcpp/support/status.h>

#include <chrono>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace grasp::server {

/// One route: POST `path` with the request message as its JSON body calls grasp.v1.GraspService's
/// `method` (google.api.http: `post: path, body: "*"`).
struct HttpRoute {
  /// The RPC's name, e.g. "PredictGrasp".
  std::string_view method;
  /// The HTTP path, e.g. "/v1/grasp:predict".
  std::string_view path;
};

/// grasp.v1.GraspService's descriptor (its methods, its full name).
const google::protobuf::ServiceDescriptor& GraspServiceDescriptor();

/// The routes of grasp.v1.GraspService, in the service's order.
const std::vector<HttpRoute>& GraspHttpRoutes();

/// The health path (GET): 200 {"status": "SERVING"} or 503 {"status": "NOT_SERVING"}.
inline constexpr std::string_view kHealthPath = "/healthz";

/// The routes as a google.api.Service configuration (YAML), for grpc-gateway's
/// --grpc_api_configuration (deploy/grpc-gateway/http-rules.yaml is this text; a test checks).
std::string HttpRulesYaml();

/// The HTTP status of a gRPC status code, by the standard mapping (google/rpc/code.proto): OK 200,
/// CANCELLED 499, INVALID_ARGUMENT / FAILED_PRECONDITION / OUT_OF_RANGE 400, DEADLINE_EXCEEDED 504,
/// NOT_FOUND 404, ALREADY_EXISTS / ABORTED 409, PERMISSION_DENIED 403, UNAUTHENTICATED 401,
/// RESOURCE_EXHAUSTED 429, UNIMPLEMENTED 501, UNAVAILABLE 503, UNKNOWN / INTERNAL / DATA_LOSS 500.
int HttpStatusOf(grpc::StatusCode code);

/// The JSON error body of a status, in the google.rpc.Status shape: {"code": <gRPC code>,
/// "message": ..., "details": [...]}, each detail of its binary details (grpc-status-details-bin:
/// ErrorInfo, BadRequest, RetryInfo) as proto3 JSON with its "@type". Details that do not parse are
/// left out.
std::string ErrorBodyJson(const grpc::Status& status);

/// The deadline an HTTP request asks for: the `grpc-timeout` header (gRPC's format: up to 8 digits
/// and a unit H, M, S, m, u or n, e.g. "10S", "500m") or else the `timeout` query parameter (a
/// google.protobuf.Duration in JSON: seconds with an "s", e.g. "2.5s"). Both empty: nullopt (no
/// deadline). @throws std::invalid_argument naming the malformed value.
std::optional<std::chrono::nanoseconds> RequestTimeout(std::string_view grpc_timeout_header,
                                                       std::string_view timeout_param);

/// The Retry-After header's value (whole seconds, at least 1) for a retry hint in ms.
std::string RetryAfterSeconds(std::string_view retry_after_ms);

}  // namespace grasp::server

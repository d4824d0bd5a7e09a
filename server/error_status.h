#pragma once
/// @file
/// gRPC statuses carrying the project's structured error details.

#include <grpcpp/support/status.h>

#include <chrono>
#include <cstddef>
#include <map>
#include <optional>
#include <string>
#include <string_view>

#include "grasp/v1/errors.pb.h"
#include "server/field_violation.h"

namespace grasp::server {

/// Most violations listed one by one in a status's details; the rest are counted in one entry.
inline constexpr size_t kMaxDetailedViolations = 20;
/// Longest description (and twice the longest field path) in a status, bytes; longer ones are cut.
inline constexpr size_t kMaxViolationBytes = 240;
/// Longest status message, bytes.
inline constexpr size_t kMaxStatusMessageBytes = 1024;
/// Largest status, message and serialised details together, bytes. Both travel in the trailing
/// metadata, whose default limit is 8 KiB; 4 KiB leaves room for the other trailers.
inline constexpr size_t kMaxStatusBytes = 4096;

/// The domain of every ErrorInfo the service sends (AIP-193).
inline constexpr std::string_view kErrorDomain = "grasp.v1";

/// ErrorInfo reasons: what a program may switch on (listed in docs/api.md).
namespace error_reason {
/// INVALID_ARGUMENT: the request broke rules; the BadRequest lists them.
inline constexpr std::string_view kInvalidFields = "INVALID_FIELDS";
/// INVALID_ARGUMENT: the request's bytes are not a message of the method's request type.
inline constexpr std::string_view kMalformedRequest = "MALFORMED_REQUEST";
/// RESOURCE_EXHAUSTED: admitting the call would pass the in-flight limit; retry after RetryInfo.
inline constexpr std::string_view kServerBusy = "SERVER_BUSY";
/// RESOURCE_EXHAUSTED: the response would pass the send limit; send fewer conditions per call.
inline constexpr std::string_view kResponseTooLarge = "RESPONSE_TOO_LARGE";
/// RESOURCE_EXHAUSTED (HTTP 413): an HTTP request body over the gateway's limit; send fewer
/// conditions per call.
inline constexpr std::string_view kRequestTooLarge = "REQUEST_TOO_LARGE";
/// PERMISSION_DENIED (HTTP 403): an HTTP request to a server on loopback whose Host is not a
/// loopback name (a page of another site reaching it through DNS rebinding).
inline constexpr std::string_view kHostNotAllowed = "HOST_NOT_ALLOWED";
/// UNAVAILABLE (HTTP 503): the HTTP/JSON gateway is draining (SIGTERM); retry on another replica.
inline constexpr std::string_view kDraining = "DRAINING";
/// UNAUTHENTICATED: no "authorization: Bearer <token>" metadata.
inline constexpr std::string_view kTokenMissing = "TOKEN_MISSING";
/// UNAUTHENTICATED: a token that is not the server's.
inline constexpr std::string_view kTokenInvalid = "TOKEN_INVALID";
/// DEADLINE_EXCEEDED: the call's deadline passed before its work was done.
inline constexpr std::string_view kDeadlineExceeded = "DEADLINE_EXCEEDED";
/// CANCELLED: the client cancelled the call.
inline constexpr std::string_view kCancelled = "CANCELLED";
/// INTERNAL: a bug; the message says what failed.
inline constexpr std::string_view kInternalError = "INTERNAL_ERROR";
}  // namespace error_reason

/// A status with `code` and `message` whose binary details (grpc-status-details-bin) are a
/// grasp.v1.RpcStatus holding an ErrorInfo {reason, kErrorDomain, metadata}, and, when
/// `retry_delay` is set, a RetryInfo with that delay. Packed with google.rpc's type URLs.
grpc::Status ErrorStatus(grpc::StatusCode code, std::string message, std::string_view reason,
                         const std::map<std::string, std::string>& metadata = {},
                         std::optional<std::chrono::milliseconds> retry_delay = std::nullopt);

/// The ErrorInfo of a status made here; nullopt if there is none.
std::optional<v1::ErrorInfo> ErrorInfoOf(const grpc::Status& status);

/// The RetryInfo delay of a status made here; nullopt if there is none.
std::optional<std::chrono::milliseconds> RetryDelayOf(const grpc::Status& status);

/// The message for `violations`: the first 5, each cut to kMaxViolationBytes, then "and N more
/// (see details)"; at most kMaxStatusMessageBytes.
std::string ViolationsMessage(const FieldViolations& violations);

/// `violations` as listed in details: at most `max_listed`, fields and descriptions cut to
/// kMaxViolationBytes, then (when some are left out) one entry "and N more violations, not listed".
FieldViolations ListedViolations(const FieldViolations& violations,
                                 size_t max_listed = kMaxDetailedViolations);

/// INVALID_ARGUMENT whose message names the first violations and whose binary details
/// (grpc-status-details-bin) are a grasp.v1.RpcStatus holding an ErrorInfo (INVALID_FIELDS, with
/// the count in metadata "violations") and a grasp.v1.BadRequest: at most
/// kMaxDetailedViolations violations, each cut to kMaxViolationBytes, then one entry with an empty
/// field saying how many more there are; message and details within kMaxStatusBytes in all,
/// however many violations there are.
grpc::Status InvalidArgumentStatus(const FieldViolations& violations);

/// Decodes the BadRequest of a status made by InvalidArgumentStatus; empty if there is none.
v1::BadRequest BadRequestOf(const grpc::Status& status);

}  // namespace grasp::server

#pragma once
/// @file
/// gRPC statuses carrying the project's structured error details.

#include <cstddef>

#include <grpcpp/support/status.h>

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

/// INVALID_ARGUMENT whose message names the first violations and whose binary details
/// (grpc-status-details-bin) are a grasp.v1.RpcStatus holding a grasp.v1.BadRequest: at most
/// kMaxDetailedViolations violations, each cut to kMaxViolationBytes, then one entry with an empty
/// field saying how many more there are; message and details within kMaxStatusBytes in all,
/// however many violations there are.
grpc::Status InvalidArgumentStatus(const FieldViolations& violations);

/// Decodes the BadRequest of a status made by InvalidArgumentStatus; empty if there is none.
v1::BadRequest BadRequestOf(const grpc::Status& status);

}  // namespace grasp::server

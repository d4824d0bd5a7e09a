#pragma once
/// @file
/// gRPC statuses carrying the project's structured error details.

#include <grpcpp/support/status.h>

#include "grasp/v1/errors.pb.h"
#include "server/field_violation.h"

namespace grasp::server {

/// INVALID_ARGUMENT whose message lists the violations (the first 10, then a count) and whose
/// binary details (grpc-status-details-bin) are a grasp.v1.RpcStatus holding a grasp.v1.BadRequest
/// with every violation.
grpc::Status InvalidArgumentStatus(const FieldViolations& violations);

/// Decodes the BadRequest of a status made by InvalidArgumentStatus; empty if there is none.
v1::BadRequest BadRequestOf(const grpc::Status& status);

}  // namespace grasp::server

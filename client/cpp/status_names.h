#pragma once
/// @file
/// Names of gRPC status codes, for the client's messages and reports.

#include <grpcpp/support/status.h>

namespace grasp::client {

/// "OK", "INVALID_ARGUMENT", ... ("UNKNOWN" for a code out of range).
const char* StatusCodeName(int code);
inline const char* StatusCodeName(grpc::StatusCode code) {
  return StatusCodeName(static_cast<int>(code));
}

}  // namespace grasp::client

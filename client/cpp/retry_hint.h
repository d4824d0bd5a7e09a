#pragma once
/// @file
/// What a refusal says about retrying it: a busy server sends how long to wait as a RetryInfo
/// detail (google.rpc.RetryInfo, in grpc-status-details-bin) and as trailers
/// (grpc-retry-pushback-ms, gRFC A6; grasp-retry-after-ms, the project's older name).

#include <grpcpp/support/status.h>
#include <grpcpp/support/string_ref.h>

#include <chrono>
#include <map>
#include <optional>

namespace grasp::client {

/// The wait the server asks for before a retry: the RetryInfo delay when the status carries one,
/// else a grpc-retry-pushback-ms or grasp-retry-after-ms trailer (ms); nullopt when it asks
/// nothing (then the refusal is not the server's "busy", and RESOURCE_EXHAUSTED is final).
std::optional<std::chrono::milliseconds> RetryHint(
    const grpc::Status& status, const std::multimap<grpc::string_ref, grpc::string_ref>& trailers);

}  // namespace grasp::client

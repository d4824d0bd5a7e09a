#pragma once
/// @file
/// When a call's long work should stop: the client cancelled it or its deadline passed.

#include <grpcpp/grpcpp.h>

#include <atomic>
#include <chrono>
#include <string>

#include "server/error_status.h"

namespace grasp::server {

/// Polled by long work (from several pool threads at once): true once the call is cancelled or its
/// deadline has passed. Afterwards Status() says which, for the call's answer.
class CallStop {
 public:
  explicit CallStop(grpc::CallbackServerContext* context)
      : context_(context), deadline_(context->deadline()) {}

  bool operator()() {
    if (context_->IsCancelled()) return true;
    const bool expired = std::chrono::system_clock::now() >= deadline_;
    if (expired) expired_.store(true);
    return expired;
  }

  /// DEADLINE_EXCEEDED "deadline expired before <what>" once the deadline passed, else CANCELLED.
  grpc::Status Status(const std::string& what) const {
    return expired_.load()
               ? ErrorStatus(grpc::StatusCode::DEADLINE_EXCEEDED, "deadline expired before " + what,
                             error_reason::kDeadlineExceeded)
               : ErrorStatus(grpc::StatusCode::CANCELLED, "the call was cancelled",
                             error_reason::kCancelled);
  }

 private:
  grpc::CallbackServerContext* context_;
  std::chrono::system_clock::time_point deadline_;
  std::atomic<bool> expired_{false};
};

}  // namespace grasp::server

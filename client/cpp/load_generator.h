#pragma once
/// @file
/// A load generator in the manner of ghz: one RPC, a number of concurrent callers, for a duration
/// or a count of calls; QPS and latency percentiles.

#include <grpcpp/grpcpp.h>

#include <chrono>
#include <functional>
#include <string>
#include <vector>

namespace grasp::client {

struct LoadOptions {
  /// Callers, each making one call at a time.
  int concurrency{4};
  /// Stop after this long (when count is 0).
  std::chrono::milliseconds duration{std::chrono::seconds(10)};
  /// Stop after this many calls in all (0: use duration).
  long count{0};
};

struct LoadReport {
  std::string rpc;
  int concurrency{0};
  long calls{0};
  long errors{0};
  double elapsed_s{0.0};
  double qps{0.0};
  double p50_s{0.0}, p90_s{0.0}, p99_s{0.0}, max_s{0.0}, mean_s{0.0};
  /// Status code name -> count, for the failed calls.
  std::vector<std::pair<std::string, long>> error_codes;
};

/// Runs `call` (one RPC with a fresh context each time; returns its status) as LoadOptions says.
LoadReport RunLoad(const std::string& rpc, const LoadOptions& options,
                   const std::function<grpc::Status(grpc::ClientContext*)>& call);

std::string FormatLoadReport(const LoadReport& report);
std::string LoadReportJson(const LoadReport& report);

}  // namespace grasp::client

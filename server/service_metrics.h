#pragma once
/// @file
/// Prometheus metrics of the service: calls and errors per method and status, latency histograms
/// per method, conditions solved.

#include <array>
#include <memory>
#include <mutex>
#include <string>

#include <prometheus/counter.h>
#include <prometheus/histogram.h>
#include <prometheus/registry.h>

namespace grasp::server {

class ServiceMetrics {
 public:
  /// Registers the metric families in `registry`.
  explicit ServiceMetrics(prometheus::Registry& registry);

  /// One finished call of `method` with gRPC status `code`, its latency and conditions solved.
  void RecordCall(const std::string& method, int code, double latency_s, int conditions_solved);

 private:
  prometheus::Family<prometheus::Counter>& calls_;
  prometheus::Family<prometheus::Histogram>& latency_;
  prometheus::Counter& conditions_solved_;
};

}  // namespace grasp::server

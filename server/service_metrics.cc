#include "server/service_metrics.h"

#include <prometheus/counter.h>

namespace grasp::server {

ServiceMetrics::ServiceMetrics(prometheus::Registry& registry)
    : calls_(prometheus::BuildCounter()
                 .Name("grasp_rpc_calls_total")
                 .Help("Finished calls by method and gRPC status code")
                 .Register(registry)),
      latency_(prometheus::BuildHistogram()
                   .Name("grasp_rpc_latency_seconds")
                   .Help("Call latency by method, from the handler's start to its finish")
                   .Register(registry)),
      conditions_solved_(prometheus::BuildCounter()
                             .Name("grasp_conditions_solved_total")
                             .Help("Grasp conditions solved successfully")
                             .Register(registry)
                             .Add({})) {}

ServiceMetrics::MethodSeries& ServiceMetrics::SeriesOf(std::string_view method) {
  auto found = series_.find(method);
  if (found != series_.end()) return found->second;
  static const prometheus::Histogram::BucketBoundaries kBuckets = {
      1e-5, 3e-5, 1e-4, 3e-4, 1e-3, 3e-3, 1e-2, 3e-2, 0.1, 0.3, 1.0, 3.0, 10.0};
  MethodSeries& series = series_[std::string(method)];
  series.latency = &latency_.Add({{"method", std::string(method)}}, kBuckets);
  return series;
}

void ServiceMetrics::RecordCall(std::string_view method, int code, double latency_s,
                                int conditions_solved) {
  prometheus::Counter* calls = nullptr;
  prometheus::Histogram* latency = nullptr;
  {
    std::lock_guard lock(mutex_);
    MethodSeries& series = SeriesOf(method);
    latency = series.latency;
    // A code that is not gRPC's is counted too, but not worth a slot.
    prometheus::Counter** slot =
        code >= 0 && code < kStatusCodes ? &series.calls[static_cast<size_t>(code)] : nullptr;
    calls = slot != nullptr ? *slot : nullptr;
    if (calls == nullptr) {
      calls = &calls_.Add({{"method", std::string(method)}, {"code", std::to_string(code)}});
      if (slot != nullptr) *slot = calls;
    }
  }
  // The series live as long as their families (the registry): safe outside the lock, and
  // prometheus-cpp's counters and histograms are thread-safe.
  calls->Increment();
  latency->Observe(latency_s);
  if (conditions_solved > 0) conditions_solved_.Increment(conditions_solved);
}

std::vector<prometheus::MetricFamily> CallbackCounter::Collect() const {
  prometheus::ClientMetric metric;
  metric.counter.value = value_();
  return {prometheus::MetricFamily{name_, help_, prometheus::MetricType::Counter, {metric}}};
}

}  // namespace grasp::server

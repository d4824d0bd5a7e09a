#pragma once
/// @file
/// Prometheus metrics of the service: calls and errors per method and status, latency histograms
/// per method, conditions solved.

#include <prometheus/collectable.h>
#include <prometheus/counter.h>
#include <prometheus/histogram.h>
#include <prometheus/metric_family.h>
#include <prometheus/registry.h>

#include <array>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace grasp::server {

class ServiceMetrics {
 public:
  /// Registers the metric families in `registry`.
  explicit ServiceMetrics(prometheus::Registry& registry);

  /// One finished call of `method` with gRPC status `code`, its latency and conditions solved.
  /// A method's series are looked up in their families once, on its first call with a code; later
  /// calls only count (no label maps built, no allocation).
  void RecordCall(std::string_view method, int code, double latency_s, int conditions_solved);

 private:
  // gRPC's status codes, OK (0) to UNAUTHENTICATED (16).
  static constexpr int kStatusCodes = 17;
  // One method's series: its latency histogram and its call counter per status code (null until
  // the first call with that code).
  struct MethodSeries {
    prometheus::Histogram* latency{nullptr};
    std::array<prometheus::Counter*, kStatusCodes> calls{};
  };
  // The series of `method`, created on first use. Requires mutex_.
  MethodSeries& SeriesOf(std::string_view method);

  prometheus::Family<prometheus::Counter>& calls_;
  prometheus::Family<prometheus::Histogram>& latency_;
  prometheus::Counter& conditions_solved_;
  std::mutex mutex_;
  // By method name; std::less<> finds a string_view without making a string.
  std::map<std::string, MethodSeries, std::less<>> series_;
};

/// A counter whose value is read at scrape time from `value` (a count kept elsewhere: the log
/// lines dropped, call_log.h). Register it with the exposer beside the registry.
class CallbackCounter : public prometheus::Collectable {
 public:
  CallbackCounter(std::string name, std::string help, std::function<double()> value)
      : name_(std::move(name)), help_(std::move(help)), value_(std::move(value)) {}

  std::vector<prometheus::MetricFamily> Collect() const override;

 private:
  std::string name_;
  std::string help_;
  std::function<double()> value_;
};

}  // namespace grasp::server

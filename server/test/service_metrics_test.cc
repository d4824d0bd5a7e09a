#include "server/service_metrics.h"

#include <gtest/gtest.h>
#include <prometheus/registry.h>

#include <map>
#include <string>
#include <thread>
#include <vector>

namespace grasp::server {
namespace {

// The value of every series of the family `name` in `registry`, by its labels ("code=0,method=X").
std::map<std::string, double> Collected(const prometheus::Registry& registry,
                                        const std::string& name) {
  std::map<std::string, double> values;
  for (const prometheus::MetricFamily& family : registry.Collect()) {
    if (family.name != name) continue;
    for (const prometheus::ClientMetric& metric : family.metric) {
      std::string labels;
      for (const prometheus::ClientMetric::Label& label : metric.label)
        labels += (labels.empty() ? "" : ",") + label.name + "=" + label.value;
      values[labels] = family.type == prometheus::MetricType::Histogram
                           ? static_cast<double>(metric.histogram.sample_count)
                           : metric.counter.value;
    }
  }
  return values;
}

TEST(ServiceMetrics, EachMethodAndCodeCountsItsOwnCallsAcrossRepeatsAndThreads) {
  prometheus::Registry registry;
  ServiceMetrics metrics(registry);
  // The series are cached after the first call: later calls must still land on their own series.
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&metrics] {
      for (int i = 0; i < 250; ++i) {
        metrics.RecordCall("PredictGrasp", 0, 1e-4, 1);
        if (i % 5 == 0) metrics.RecordCall("PredictGrasp", 3, 2e-5, 0);
        if (i % 10 == 0) metrics.RecordCall(std::string("EvaluateConditions"), 0, 0.02, 7);
      }
    });
  }
  for (std::thread& t : threads) t.join();
  metrics.RecordCall("PredictGrasp", 99, 1e-3, 0);  // not a gRPC code: still counted

  const std::map<std::string, double> calls = Collected(registry, "grasp_rpc_calls_total");
  EXPECT_EQ(calls.at("code=0,method=PredictGrasp"), 1000.0);
  EXPECT_EQ(calls.at("code=3,method=PredictGrasp"), 200.0);
  EXPECT_EQ(calls.at("code=0,method=EvaluateConditions"), 100.0);
  EXPECT_EQ(calls.at("code=99,method=PredictGrasp"), 1.0);
  EXPECT_EQ(calls.size(), 4u);

  const std::map<std::string, double> latency = Collected(registry, "grasp_rpc_latency_seconds");
  EXPECT_EQ(latency.at("method=PredictGrasp"), 1201.0);
  EXPECT_EQ(latency.at("method=EvaluateConditions"), 100.0);

  EXPECT_EQ(Collected(registry, "grasp_conditions_solved_total").at(""), 1000.0 + 7.0 * 100.0);
}

}  // namespace
}  // namespace grasp::server

// Overload: twice (and more) the measured capacity for 30 s (GRASP_OVERLOAD_SECONDS) against a
// real server. It must stay up with bounded memory, refuse what it cannot take at once with
// RESOURCE_EXHAUSTED instead of queueing it, keep serving what it admits, and be back to normal
// latency within seconds after the load stops.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <mutex>
#include <thread>
#include <vector>

#include "tests/support/example_requests.h"
#include "tests/support/process_stats.h"
#include "tests/support/server_process.h"

namespace grasp {
namespace {

using Clock = std::chrono::steady_clock;

double Seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<size_t>(q * static_cast<double>(v.size())))];
}

struct Outcome {
  std::vector<double> ok_latency, busy_latency;
  std::vector<int> other_codes;
};

// `callers` threads send the batch, one call at a time each, for `duration`; a caller refused as
// busy waits `pause` (a client's backoff) before its next call.
Outcome Load(client::GraspClient& client, const v1::EvaluateConditionsRequest& batch, int callers,
             std::chrono::milliseconds duration, std::chrono::milliseconds pause) {
  Outcome outcome;
  std::mutex mutex;
  const auto until = Clock::now() + duration;
  std::vector<std::thread> threads;
  for (int t = 0; t < callers; ++t) {
    threads.emplace_back([&] {
      while (Clock::now() < until) {
        grpc::ClientContext context;
        context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(20));
        v1::EvaluateConditionsResponse response;
        const auto start = Clock::now();
        const grpc::Status status = client.stub().EvaluateConditions(&context, batch, &response);
        const double latency = Seconds(Clock::now() - start);
        std::lock_guard lock(mutex);
        if (status.ok()) {
          outcome.ok_latency.push_back(latency);
        } else if (status.error_code() == grpc::StatusCode::RESOURCE_EXHAUSTED) {
          outcome.busy_latency.push_back(latency);
        } else {
          outcome.other_codes.push_back(status.error_code());
        }
        if (!status.ok()) std::this_thread::sleep_for(pause);
      }
    });
  }
  for (auto& t : threads) t.join();
  return outcome;
}

double SequentialMedian(client::GraspClient& client, const v1::EvaluateConditionsRequest& batch,
                        int calls) {
  std::vector<double> latency;
  for (int i = 0; i < calls; ++i) {
    v1::EvaluateConditionsResponse response;
    grpc::ClientContext context;
    const auto start = Clock::now();
    EXPECT_TRUE(client.stub().EvaluateConditions(&context, batch, &response).ok());
    latency.push_back(Seconds(Clock::now() - start));
  }
  return Percentile(latency, 0.5);
}

TEST(Overload, TwiceTheCapacityIsRefusedFastWhileAdmittedWorkIsServed) {
  const char* env = std::getenv("GRASP_OVERLOAD_SECONDS");
  const int overload_s = env != nullptr ? std::max(1, std::atoi(env)) : 30;
  // 200 conditions per call; at most 2,000 conditions (10 calls) admitted at once.
  test::ServerProcess server({"--threads", "2", "--max-batch", "1000", "--max-in-flight", "2000"});
  client::GraspClient client(server.ClientOptionsFor());
  ASSERT_TRUE(test::WaitHealthy(client));
  const v1::EvaluateConditionsRequest batch = test::ExampleBatch(200);

  (void)SequentialMedian(client, batch, 5);  // warm up
  const double baseline_s = SequentialMedian(client, batch, 20);
  // Capacity: 4 callers keep both workers busy without ever reaching the limit.
  const auto capacity_run = std::chrono::seconds(3);
  const Outcome capacity = Load(client, batch, 4, capacity_run, std::chrono::milliseconds(10));
  ASSERT_TRUE(capacity.busy_latency.empty() && capacity.other_codes.empty());
  const double capacity_qps = static_cast<double>(capacity.ok_latency.size()) / 3.0;
  const long rss_before = test::ResidentBytes(server.pid());

  std::atomic<bool> loading{true};
  long rss_peak = 0;
  std::thread watcher([&] {
    while (loading) {
      rss_peak = std::max(rss_peak, test::ResidentBytes(server.pid()));
      std::this_thread::sleep_for(std::chrono::milliseconds(200));
    }
  });
  const auto start = Clock::now();
  // 64 callers, 12,800 conditions wanted at once against a limit of 2,000; a refused caller tries
  // again after 2 ms.
  const Outcome over =
      Load(client, batch, 64, std::chrono::seconds(overload_s), std::chrono::milliseconds(2));
  const double elapsed = Seconds(Clock::now() - start);
  loading = false;
  watcher.join();

  const double offered_qps =
      static_cast<double>(over.ok_latency.size() + over.busy_latency.size()) / elapsed;
  const double served_qps = static_cast<double>(over.ok_latency.size()) / elapsed;
  std::printf(
      "overload: baseline %.1f ms per call, capacity %.1f calls/s; for %.0f s offered %.1f calls/s "
      "(%.1fx), served %.1f/s; busy refusals p50 %.2f ms p99 %.2f ms; admitted p50 %.1f ms p99 "
      "%.1f ms "
      "max %.1f ms; RSS %.1f MB before, %.1f MB peak\n",
      1e3 * baseline_s, capacity_qps, elapsed, offered_qps, offered_qps / capacity_qps, served_qps,
      1e3 * Percentile(over.busy_latency, 0.5), 1e3 * Percentile(over.busy_latency, 0.99),
      1e3 * Percentile(over.ok_latency, 0.5), 1e3 * Percentile(over.ok_latency, 0.99),
      1e3 * Percentile(over.ok_latency, 1.0), static_cast<double>(rss_before) / 1e6,
      static_cast<double>(rss_peak) / 1e6);

  // Under the sanitizers (GRASP_SANITIZED, set by the sanitize preset) the server is about 13x
  // slower, the 64 instrumented client threads starve it, and ASan's quarantine holds freed
  // memory: throughput, queueing latency and memory say nothing there, so only the behaviour is
  // checked (every call served or refused as busy, refusals fast, the server up and back to
  // normal).
  const bool sanitized = std::getenv("GRASP_SANITIZED") != nullptr;
  EXPECT_GE(offered_qps, 2.0 * capacity_qps) << "the load was not twice the capacity";
  EXPECT_TRUE(over.other_codes.empty())
      << over.other_codes.size() << " calls failed otherwise, first code "
      << over.other_codes.front();
  EXPECT_FALSE(over.busy_latency.empty()) << "nothing was refused: the limit was never reached";
  // Fast refusals: typically quicker than half an unloaded call, and even the slowest ones (the
  // clients and the server share two cores) quicker than a typical admitted call, which waits.
  EXPECT_LT(Percentile(over.busy_latency, 0.5), 0.5 * baseline_s);
  EXPECT_LT(Percentile(over.busy_latency, 0.99), Percentile(over.ok_latency, 0.5));
  if (!sanitized) {
    // Admitted calls wait behind at most the limit's worth of work (10 calls on 2 workers).
    EXPECT_LT(Percentile(over.ok_latency, 0.99), 20 * baseline_s + 0.5);
    EXPECT_GE(served_qps, 0.5 * capacity_qps)
        << "the server stopped doing useful work under overload";
    EXPECT_LT(rss_peak, rss_before + 200'000'000L) << "memory grew under overload";
  }
  EXPECT_FALSE(over.ok_latency.empty()) << "nothing was served under overload";

  // Back to normal within seconds.
  std::this_thread::sleep_for(std::chrono::seconds(1));
  const double after_s = SequentialMedian(client, batch, 20);
  std::printf("overload: 1 s after the load, median %.1f ms per call (baseline %.1f ms)\n",
              1e3 * after_s, 1e3 * baseline_s);
  EXPECT_LT(after_s, 2.0 * baseline_s + 0.005);
  bool serving = false;
  EXPECT_TRUE(client.CheckHealth("", &serving).ok() && serving);
  server.Signal(SIGTERM);
  EXPECT_EQ(server.Wait(std::chrono::seconds(20)), std::optional<int>(0));
}

}  // namespace
}  // namespace grasp

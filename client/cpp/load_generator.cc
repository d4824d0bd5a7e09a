#include "client/cpp/load_generator.h"

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <map>
#include <mutex>
#include <thread>

#include "client/cpp/status_names.h"

namespace grasp::client {
namespace {

double Percentile(const std::vector<double>& sorted, double p) {
  if (sorted.empty()) return 0.0;
  const size_t k = static_cast<size_t>(std::ceil(p * static_cast<double>(sorted.size()))) - 1;
  return sorted[std::min(k, sorted.size() - 1)];
}

}  // namespace

LoadReport RunLoad(const std::string& rpc, const LoadOptions& options,
                   const std::function<grpc::Status(grpc::ClientContext*)>& call) {
  using Clock = std::chrono::steady_clock;
  const int n = std::max(1, options.concurrency);
  std::atomic<long> issued{0};
  std::mutex mutex;
  std::vector<double> latencies;
  std::map<int, long> errors;
  const auto start = Clock::now();
  const auto stop_at = start + options.duration;
  auto caller = [&] {
    std::vector<double> mine;
    std::map<int, long> my_errors;
    for (;;) {
      if (options.count > 0 ? issued.fetch_add(1) >= options.count : Clock::now() >= stop_at) break;
      grpc::ClientContext context;
      context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(60));
      const auto t0 = Clock::now();
      const grpc::Status status = call(&context);
      mine.push_back(std::chrono::duration<double>(Clock::now() - t0).count());
      if (!status.ok()) ++my_errors[status.error_code()];
    }
    std::lock_guard lock(mutex);
    latencies.insert(latencies.end(), mine.begin(), mine.end());
    for (const auto& [code, count] : my_errors) errors[code] += count;
  };
  std::vector<std::thread> threads;
  for (int i = 0; i < n; ++i) threads.emplace_back(caller);
  for (std::thread& t : threads) t.join();
  LoadReport r;
  r.rpc = rpc;
  r.concurrency = n;
  r.elapsed_s = std::chrono::duration<double>(Clock::now() - start).count();
  r.calls = static_cast<long>(latencies.size());
  std::sort(latencies.begin(), latencies.end());
  for (const auto& [code, count] : errors) {
    r.errors += count;
    r.error_codes.emplace_back(StatusCodeName(code), count);
  }
  r.qps = r.elapsed_s > 0 ? static_cast<double>(r.calls) / r.elapsed_s : 0.0;
  r.p50_s = Percentile(latencies, 0.50);
  r.p90_s = Percentile(latencies, 0.90);
  r.p99_s = Percentile(latencies, 0.99);
  r.max_s = latencies.empty() ? 0.0 : latencies.back();
  double sum = 0.0;
  for (double l : latencies) sum += l;
  r.mean_s = latencies.empty() ? 0.0 : sum / static_cast<double>(latencies.size());
  return r;
}

std::string FormatLoadReport(const LoadReport& r) {
  char buffer[512];
  std::snprintf(buffer, sizeof buffer,
                "%s  concurrency %d  calls %ld  errors %ld  %.2f s\n"
                "  QPS %.1f   latency ms: mean %.3f  p50 %.3f  p90 %.3f  p99 %.3f  max %.3f\n",
                r.rpc.c_str(), r.concurrency, r.calls, r.errors, r.elapsed_s, r.qps, 1e3 * r.mean_s,
                1e3 * r.p50_s, 1e3 * r.p90_s, 1e3 * r.p99_s, 1e3 * r.max_s);
  std::string out = buffer;
  for (const auto& [name, count] : r.error_codes)
    out += "  " + name + ": " + std::to_string(count) + "\n";
  return out;
}

std::string LoadReportJson(const LoadReport& r) {
  char buffer[512];
  std::snprintf(
      buffer, sizeof buffer,
      "{\"rpc\":\"%s\",\"concurrency\":%d,\"calls\":%ld,\"errors\":%ld,\"elapsed_s\":%.6f,"
      "\"qps\":%.3f,\"latency_s\":{\"mean\":%.9f,\"p50\":%.9f,\"p90\":%.9f,\"p99\":%.9f,"
      "\"max\":%.9f}}",
      r.rpc.c_str(), r.concurrency, r.calls, r.errors, r.elapsed_s, r.qps, r.mean_s, r.p50_s,
      r.p90_s, r.p99_s, r.max_s);
  return buffer;
}

}  // namespace grasp::client

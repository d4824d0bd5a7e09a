// A call whose deadline expires stops costing CPU soon after: measured on a real server process
// from its CPU time in /proc.
#include <algorithm>
#include <thread>

#include <gtest/gtest.h>

#include "tests/support/example_requests.h"
#include "tests/support/process_stats.h"
#include "tests/support/server_process.h"

namespace grasp {
namespace {

using Clock = std::chrono::steady_clock;

struct AfterExpiry {
  double needed_s;          // wall time the whole batch would have taken
  double cpu_after_s;       // server CPU in the 2 s after the client saw DEADLINE_EXCEEDED
  double quiet_after_s;     // from then until a 100 ms window with under 10 ms of CPU; -1: never
};

AfterExpiry Measure(test::ServerProcess& server, client::GraspClient& client, int n, double per_condition_s) {
  const v1::EvaluateConditionsRequest batch = test::ExampleBatch(n);
  v1::EvaluateConditionsResponse response;
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::milliseconds(100));
  const grpc::Status status = client.stub().EvaluateConditions(&context, batch, &response);
  const auto expired_at = Clock::now();
  EXPECT_EQ(status.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED);
  const double cpu_at_expiry = test::CpuSeconds(server.pid());
  std::vector<std::pair<double, double>> samples;  // (s after expiry, CPU s since expiry)
  while (std::chrono::duration<double>(Clock::now() - expired_at).count() < 2.0) {
    samples.emplace_back(std::chrono::duration<double>(Clock::now() - expired_at).count(),
                         test::CpuSeconds(server.pid()) - cpu_at_expiry);
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  AfterExpiry result{per_condition_s * n, samples.back().second, -1.0};
  for (size_t i = 0; i < samples.size() && result.quiet_after_s < 0; ++i) {
    for (size_t j = i; j < samples.size(); ++j) {
      if (samples[j].first - samples[i].first >= 0.1) {
        if (samples[j].second - samples[i].second < 0.01) result.quiet_after_s = samples[i].first;
        break;
      }
    }
  }
  std::printf("deadline: %d conditions (%.1f MB), 100 ms deadline, %.2f s of work needed: server CPU %.3f s "
              "in the 2 s after expiry, quiet %.0f ms after it\n",
              n, static_cast<double>(batch.ByteSizeLong()) / 1e6, result.needed_s, result.cpu_after_s,
              1e3 * result.quiet_after_s);
  return result;
}

TEST(Deadline, AnExpiredBatchStopsConsumingCpuSoonAfter) {
  test::ServerProcess server({"--threads", "2", "--max-batch", "20000", "--max-in-flight", "20000"});
  client::ClientOptions options = server.ClientOptionsFor();
  options.chunk_size = 20000;  // sets the channel's message size limits
  client::GraspClient client(options);
  ASSERT_TRUE(test::WaitHealthy(client));
  v1::EvaluateConditionsResponse response;
  const auto probe_start = Clock::now();
  ASSERT_TRUE(client.EvaluateConditions(test::ExampleBatch(400), &response).ok());
  const double per_condition_s = std::chrono::duration<double>(Clock::now() - probe_start).count() / 400;

  // The largest batch by default. Had the server carried on, its two workers would have spent
  // about 2 x needed_s of CPU over needed_s of wall time; it must stop within a tenth of that
  // (the bounds scale with the build's speed: the sanitizer build is several times slower).
  const AfterExpiry typical = Measure(server, client, 10000, per_condition_s);
  ASSERT_GT(typical.needed_s, 0.5) << "the batch is too small to show anything";
  EXPECT_GE(typical.quiet_after_s, 0.0) << "the server never went quiet";
  EXPECT_LT(typical.quiet_after_s, 0.1 * typical.needed_s + 0.05);
  EXPECT_LT(typical.cpu_after_s, 0.1 * 2 * typical.needed_s);

  // Twice that: gRPC still receives and parses the message after the client has given up (the
  // handler, which checks the deadline first, only sees it then), so quiet comes later, but comes.
  const AfterExpiry large = Measure(server, client, 20000, per_condition_s);
  EXPECT_GE(large.quiet_after_s, 0.0) << "the server never went quiet";
  EXPECT_LT(large.quiet_after_s, 0.25 * large.needed_s + 0.05);
  EXPECT_LT(large.cpu_after_s, 0.25 * 2 * large.needed_s);
}

}  // namespace
}  // namespace grasp

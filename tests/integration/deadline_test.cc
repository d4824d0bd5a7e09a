// A call whose deadline expires stops costing CPU soon after: measured on a real server process
// from its CPU time in /proc.
#include <gtest/gtest.h>

#include <algorithm>
#include <thread>

#include "tests/support/example_requests.h"
#include "tests/support/process_stats.h"
#include "tests/support/server_process.h"

namespace grasp {
namespace {

using Clock = std::chrono::steady_clock;

struct AfterExpiry {
  double needed_s;       // wall time the whole call would have taken
  double cpu_after_s;    // server CPU in the 2 s after the client saw DEADLINE_EXCEEDED
  double quiet_after_s;  // from then until a 100 ms window with under 10 ms of CPU; -1: never
};

// The server's CPU from `expired_at` (when the client saw DEADLINE_EXCEEDED), sampled every 10 ms
// for 2 s; needed_s is left to the caller.
AfterExpiry SampleAfterExpiry(pid_t server, Clock::time_point expired_at) {
  const double cpu_at_expiry = test::CpuSeconds(server);
  std::vector<std::pair<double, double>> samples;  // (s after expiry, CPU s since expiry)
  while (std::chrono::duration<double>(Clock::now() - expired_at).count() < 2.0) {
    samples.emplace_back(std::chrono::duration<double>(Clock::now() - expired_at).count(),
                         test::CpuSeconds(server) - cpu_at_expiry);
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  AfterExpiry result{0.0, samples.back().second, -1.0};
  for (size_t i = 0; i < samples.size() && result.quiet_after_s < 0; ++i) {
    for (size_t j = i; j < samples.size(); ++j) {
      if (samples[j].first - samples[i].first >= 0.1) {
        if (samples[j].second - samples[i].second < 0.01) result.quiet_after_s = samples[i].first;
        break;
      }
    }
  }
  return result;
}

AfterExpiry Measure(test::ServerProcess& server, client::GraspClient& client, int n,
                    double per_condition_s) {
  const v1::EvaluateConditionsRequest batch = test::ExampleBatch(n);
  v1::EvaluateConditionsResponse response;
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::milliseconds(100));
  const grpc::Status status = client.stub().EvaluateConditions(&context, batch, &response);
  const auto expired_at = Clock::now();
  EXPECT_EQ(status.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED);
  AfterExpiry result = SampleAfterExpiry(server.pid(), expired_at);
  result.needed_s = per_condition_s * n;
  std::printf(
      "deadline: %d conditions (%.1f MB), 100 ms deadline, %.2f s of work needed: server CPU %.3f "
      "s "
      "in the 2 s after expiry, quiet %.0f ms after it\n",
      n, static_cast<double>(batch.ByteSizeLong()) / 1e6, result.needed_s, result.cpu_after_s,
      1e3 * result.quiet_after_s);
  return result;
}

TEST(Deadline, AnExpiredBatchStopsConsumingCpuSoonAfter) {
  test::ServerProcess server(
      {"--threads", "2", "--max-batch", "20000", "--max-in-flight", "20000"});
  client::ClientOptions options = server.ClientOptionsFor();
  options.chunk_size = 20000;  // sets the channel's message size limits
  client::GraspClient client(options);
  ASSERT_TRUE(test::WaitHealthy(client));
  v1::EvaluateConditionsResponse response;
  const auto probe_start = Clock::now();
  ASSERT_TRUE(client.EvaluateConditions(test::ExampleBatch(400), &response).ok());
  const double per_condition_s =
      std::chrono::duration<double>(Clock::now() - probe_start).count() / 400;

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

// Issue 15 item 6: a soft-finger SweepGripForce kept 2 s of CPU busy after a 50 ms deadline, as
// the sweep never looked at it. It now polls the deadline before each grip force's solve.
TEST(Deadline, AnExpiredSoftFingerSweepStopsConsumingCpuSoonAfter) {
  test::ServerProcess server({"--threads", "2"});
  client::GraspClient client(server.ClientOptionsFor());
  ASSERT_TRUE(test::WaitHealthy(client));
  v1::SweepGripForceRequest sweep;
  *sweep.mutable_condition() = test::ExampleConditionMessage();
  sweep.mutable_condition()->mutable_object_weight()->set_weight_n(2.0);
  for (int j = 0; j < 12; ++j) {  // sign-dependent weights: the costliest search per point
    sweep.mutable_condition()->mutable_weights()->mutable_sign_dependent()->add_positive_torque(
        1.0);
    sweep.mutable_condition()->mutable_weights()->mutable_sign_dependent()->add_negative_torque(
        3.0);
  }
  for (int i = 0; i < 3; ++i) {
    sweep.mutable_condition()->mutable_contacts(i)->set_model(v1::CONTACT_MODEL_SOFT_FINGER);
    sweep.mutable_condition()->mutable_contacts(i)->set_torsional_friction_m(0.005);
  }
  for (int i = 0; i < 1000; ++i) sweep.add_grip_forces_n(1.0 + 0.05 * i);  // the longest sweep
  // The time of the whole sweep, once.
  v1::SweepGripForceResponse response;
  const auto whole_start = Clock::now();
  ASSERT_TRUE(client.SweepGripForce(sweep, &response).ok());
  const double needed_s = std::chrono::duration<double>(Clock::now() - whole_start).count();
  const double per_point_s = needed_s / 1000;

  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::milliseconds(50));
  const grpc::Status status = client.stub().SweepGripForce(&context, sweep, &response);
  const auto expired_at = Clock::now();
  EXPECT_EQ(status.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED);
  AfterExpiry after = SampleAfterExpiry(server.pid(), expired_at);
  after.needed_s = needed_s;
  std::printf(
      "deadline: soft-finger sweep of 1000 grip forces (%.2f ms each, %.2f s in all), 50 ms "
      "deadline: "
      "server CPU %.3f s in the 2 s after expiry, quiet %.0f ms after it\n",
      1e3 * per_point_s, after.needed_s, after.cpu_after_s, 1e3 * after.quiet_after_s);
  ASSERT_GT(after.needed_s, 0.6) << "the sweep is too short to show anything";
  // Had it carried on, one worker would have spent all but 50 ms of needed_s (up to the 2 s
  // sampled). Generous bounds (the machine is shared; the sanitizer build is several times
  // slower): a quarter second and five points.
  EXPECT_GE(after.quiet_after_s, 0.0) << "the server never went quiet";
  EXPECT_LT(after.quiet_after_s, 0.25 + 5 * per_point_s);
  EXPECT_LT(after.cpu_after_s, 0.25 + 5 * per_point_s);
}

}  // namespace
}  // namespace grasp

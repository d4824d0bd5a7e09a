// A server restarted (SIGTERM, then a new process on the same port) while clients are busy: every
// call completes with the right answer or fails with a clean, retryable status, and batches sent
// with retries complete with every condition id exactly once. Two restarts, 1.5 s apart.
#include <google/protobuf/util/message_differencer.h>
#include <gtest/gtest.h>

#include <atomic>
#include <map>
#include <mutex>
#include <set>
#include <thread>
#include <vector>

#include "tests/support/batch_comparison.h"
#include "tests/support/example_requests.h"
#include "tests/support/server_process.h"

namespace grasp {
namespace {

using google::protobuf::util::MessageDifferencer;
using Clock = std::chrono::steady_clock;

TEST(RestartUnderLoad, EveryCallIsRightOrCleanlyRetryableAndBatchesLoseNothing) {
  auto server = std::make_unique<test::ServerProcess>(std::vector<std::string>{"--threads", "2"});
  const int port = server->port();
  client::ClientOptions options = server->ClientOptionsFor();
  client::GraspClient probe(options);
  ASSERT_TRUE(test::WaitHealthy(probe));

  // The right answers, from the first server before any restart.
  v1::PredictGraspRequest predict;
  *predict.mutable_condition() = test::ExampleConditionMessage();
  v1::PredictGraspResponse expected_prediction;
  ASSERT_TRUE(probe.PredictGrasp(predict, &expected_prediction).ok());
  const v1::EvaluateConditionsRequest batch = test::ExampleBatch(2000);
  client::ClientOptions batch_options = options;
  batch_options.chunk_size = 200;
  batch_options.max_in_flight = 2;
  // 50 ms doubling up to the 5 s cap: 20 attempts span about 66 s, far more than a restart (under
  // the sanitizers a drain took 9.6 s, and 12 attempts, 26 s, once ran out)
  batch_options.max_attempts = 20;
  batch_options.initial_backoff = std::chrono::milliseconds(50);
  v1::EvaluateConditionsResponse expected_batch;
  ASSERT_TRUE(client::GraspClient(batch_options).EvaluateConditions(batch, &expected_batch).ok());

  std::atomic<bool> running{true};
  std::mutex mutex;
  std::map<int, long> predict_codes;  // status code -> calls, without retries
  long wrong_answers = 0;
  std::vector<std::string> odd_messages;
  std::vector<grpc::Status> batch_failures;
  int batches_done = 0, batches_spanning_restart = 0;
  std::atomic<int> restarts{0};

  std::vector<std::thread> callers;
  for (int t = 0; t < 2; ++t) {
    callers.emplace_back([&] {
      client::ClientOptions single = options;
      single.max_attempts = 1;  // see every status as it comes
      single.deadline = std::chrono::seconds(10);
      client::GraspClient c(single);
      while (running) {
        v1::PredictGraspResponse response;
        const grpc::Status status = c.PredictGrasp(predict, &response);
        std::lock_guard lock(mutex);
        ++predict_codes[status.error_code()];
        if (status.error_code() == grpc::StatusCode::CANCELLED)
          odd_messages.push_back(status.error_message());
        if (status.ok() && !MessageDifferencer::Equals(response, expected_prediction))
          ++wrong_answers;
        if (!status.ok()) std::this_thread::sleep_for(std::chrono::milliseconds(5));
      }
    });
  }
  callers.emplace_back([&] {
    client::GraspClient c(batch_options);
    while (running) {
      const int restarts_before = restarts;
      v1::EvaluateConditionsResponse response;
      const grpc::Status status = c.EvaluateConditions(batch, &response);
      std::lock_guard lock(mutex);
      if (!status.ok()) {
        batch_failures.push_back(status);
        continue;
      }
      ++batches_done;
      if (restarts != restarts_before) ++batches_spanning_restart;
      std::set<std::string> ids;
      for (const auto& r : response.results()) ids.insert(r.id());
      EXPECT_EQ(ids.size(), static_cast<size_t>(batch.conditions_size()));
      EXPECT_TRUE(test::SameBatchResponse(response, expected_batch));
    }
  });

  for (int round = 0; round < 2; ++round) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1500));
    const auto stop_start = Clock::now();
    server->Signal(SIGTERM);
    ASSERT_EQ(server->Wait(std::chrono::seconds(30)), std::optional<int>(0));
    const double drained_s = std::chrono::duration<double>(Clock::now() - stop_start).count();
    server =
        std::make_unique<test::ServerProcess>(std::vector<std::string>{"--threads", "2"}, port);
    ASSERT_EQ(server->port(), port);
    ++restarts;
    std::printf(
        "restart %d: drained and exited 0 in %.2f s, serving again on port %d %.2f s after "
        "SIGTERM\n",
        round + 1, drained_s, port,
        std::chrono::duration<double>(Clock::now() - stop_start).count());
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  running = false;
  for (auto& t : callers) t.join();

  std::lock_guard lock(mutex);
  std::string codes;
  for (const auto& [code, n] : predict_codes)
    codes += " " + std::to_string(code) + ":" + std::to_string(n);
  std::printf(
      "restart under load: PredictGrasp calls by status code%s; %d batches complete (%d across a "
      "restart), %zu failed\n",
      codes.c_str(), batches_done, batches_spanning_restart, batch_failures.size());
  EXPECT_EQ(wrong_answers, 0);
  for (const std::string& m : odd_messages)
    std::printf("  CANCELLED by the server: %s\n", m.c_str());
  // OK, or what the clients retry (proto/grasp/v1/grasp_service.proto): UNAVAILABLE, and CANCELLED
  // (a call the old server had received but not started when it shut down; these clients never
  // cancel). Nothing else: no INTERNAL, no DEADLINE_EXCEEDED, no wrong answer.
  for (const auto& [code, n] : predict_codes) {
    EXPECT_TRUE(code == grpc::StatusCode::OK || code == grpc::StatusCode::UNAVAILABLE ||
                code == grpc::StatusCode::CANCELLED)
        << n << " calls ended with status code " << code << ", neither OK nor retryable";
  }
  EXPECT_GT(predict_codes[grpc::StatusCode::OK], 0);
  for (const auto& failure : batch_failures)
    ADD_FAILURE() << "a batch failed: " << failure.error_message();
  EXPECT_GE(batches_spanning_restart, 1) << "no batch was in flight across a restart";
}

}  // namespace
}  // namespace grasp

// The grasp-server binary: started on a free loopback port, health, both RPCs, SIGTERM drain.
#include "tests/support/server_process.h"

#include <fcntl.h>
#include <google/protobuf/util/message_differencer.h>
#include <gtest/gtest.h>
#include <spawn.h>
#include <sys/wait.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <future>
#include <iterator>
#include <string>
#include <thread>
#include <vector>

#include "grasp/core/models/predict_grasp.h"
#include "server/batch_evaluation.h"
#include "server/proto_conversion.h"
#include "tests/support/example_requests.h"

namespace grasp {
namespace {

using google::protobuf::util::MessageDifferencer;

// Runs grasp-server with `args` until it exits (at most 20 s, then SIGKILL); its stderr in `log`.
// Returns its exit code, or -1 when it kept running.
int RunServerToExit(std::vector<std::string> args, std::string* log) {
  const std::string log_path = (std::filesystem::temp_directory_path() /
                                ("grasp-run-" + std::to_string(::getpid()) + ".log"))
                                   .string();
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 2, log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                   0600);
  args.insert(args.begin(), GRASP_SERVER_PATH);
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  const int spawned = posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (spawned != 0) return -2;
  int status = 0;
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  bool exited = false;
  while (!exited && std::chrono::steady_clock::now() < until) {
    exited = ::waitpid(pid, &status, WNOHANG) == pid;
    if (!exited) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  if (!exited) {
    ::kill(pid, SIGKILL);
    ::waitpid(pid, &status, 0);
  }
  std::ifstream in(log_path);
  log->assign((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::filesystem::remove(log_path);
  if (!exited) return -1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -WTERMSIG(status);
}

TEST(ServerProcess, ASecondServerOnAPortInUseFailsToStartNamingIt) {
  test::ServerProcess first;
  const std::string address = first.address();
  std::string text;
  const int code = RunServerToExit({"--address", address, "--metrics-address", ""}, &text);
  ASSERT_NE(code, -1) << "the second server kept running on a port in use";
  EXPECT_GT(code, 0);
  EXPECT_NE(text.find("cannot listen on " + address), std::string::npos) << text;
  // The first one still serves.
  client::GraspClient client(first.ClientOptionsFor());
  EXPECT_TRUE(test::WaitHealthy(client));
}

// Start-up mistakes stop the start with a message that names the flag and the file, instead of a
// server that runs but cannot be found or reached.
TEST(ServerProcess, StartupMistakesAreRefusedNamingTheFile) {
  std::string text;
  EXPECT_EQ(RunServerToExit({"--address", "127.0.0.1:0", "--metrics-address", "", "--port-file",
                             "/nonexistent-dir/port"},
                            &text),
            1);
  EXPECT_NE(text.find("cannot write --port-file /nonexistent-dir/port"), std::string::npos) << text;

  const std::string not_pem =
      (std::filesystem::temp_directory_path() / ("grasp-not-pem-" + std::to_string(::getpid())))
          .string();
  std::ofstream(not_pem) << "not a certificate\n";
  EXPECT_EQ(RunServerToExit({"--address", "127.0.0.1:0", "--metrics-address", "", "--tls-cert",
                             not_pem, "--tls-key", not_pem},
                            &text),
            1);
  EXPECT_NE(text.find("--tls-key " + not_pem + ": no PEM PRIVATE KEY in it"), std::string::npos)
      << text;
  EXPECT_EQ(RunServerToExit({"--address", "127.0.0.1:0", "--metrics-address", "", "--tls-cert",
                             "/nonexistent-cert.pem", "--tls-key", "/nonexistent-key.pem"},
                            &text),
            1);
  EXPECT_NE(text.find("--tls-key /nonexistent-key.pem: cannot read it"), std::string::npos) << text;
  std::filesystem::remove(not_pem);

  EXPECT_EQ(RunServerToExit({"--address", "127.0.0.1:99999"}, &text), 2);
  EXPECT_NE(text.find("0..65535"), std::string::npos) << text;
}

// A connection without calls is closed after --max-connection-idle (it holds a descriptor and
// memory); the client reconnects on its next call.
TEST(ServerProcess, AnIdleConnectionIsClosedAndTheNextCallReconnects) {
  test::ServerProcess server({"--max-connection-idle", "1"});
  auto channel = grpc::CreateChannel(server.address(), grpc::InsecureChannelCredentials());
  auto stub = v1::GraspService::NewStub(channel);
  auto predict = [&] {
    v1::PredictGraspRequest request;
    *request.mutable_condition() = test::ExampleConditionMessage();
    v1::PredictGraspResponse response;
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(20));
    context.set_wait_for_ready(true);
    return stub->PredictGrasp(&context, request, &response);
  };
  ASSERT_TRUE(predict().ok());
  EXPECT_EQ(channel->GetState(false), GRPC_CHANNEL_READY);
  bool closed = false;
  const auto idle_since = std::chrono::steady_clock::now();
  for (int i = 0; i < 200 && !closed; ++i) {  // 1 s idle, then the server's GOAWAY
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    closed = channel->GetState(false) != GRPC_CHANNEL_READY;
  }
  std::printf("an idle connection closed by the server %.2f s after its last call\n",
              std::chrono::duration<double>(std::chrono::steady_clock::now() - idle_since).count());
  EXPECT_TRUE(closed) << "the connection was still open 10 s after its last call";
  EXPECT_TRUE(predict().ok()) << "the next call reconnects";
}

TEST(ServerProcess, ServesBothRpcsAndFinishesABatchInFlightOnSigterm) {
  test::ServerProcess server({"--threads", "1", "--grace-period", "60"});
  client::GraspClient client(server.ClientOptionsFor());
  ASSERT_TRUE(test::WaitHealthy(client));
  bool serving = false;
  ASSERT_TRUE(client.CheckHealth("grasp.v1.GraspService", &serving).ok());
  EXPECT_TRUE(serving);

  v1::PredictGraspRequest predict;
  *predict.mutable_condition() = test::ExampleConditionMessage();
  v1::PredictGraspResponse predicted;
  ASSERT_TRUE(client.PredictGrasp(predict, &predicted).ok());
  v1::Prediction in_process;  // the core's own prediction of the same condition, converted
  server::ToProto(grasp::core::PredictGrasp(server::ToCore(predict.condition(), {})),
                  server::kEveryPredictionField, &in_process);
  EXPECT_TRUE(MessageDifferencer::Equals(predicted.prediction(), in_process));

  // A batch that takes about 2 s on one thread (timed on this machine with a small one first), in
  // one chunk; SIGTERM while it is in flight.
  v1::EvaluateConditionsResponse probe;
  ASSERT_TRUE(client.EvaluateConditions(test::ExampleBatch(20), &probe).ok());  // warm up
  const auto start = std::chrono::steady_clock::now();
  ASSERT_TRUE(client.EvaluateConditions(test::ExampleBatch(200), &probe).ok());
  const double per_condition_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() / 200;
  const int n = std::clamp(static_cast<int>(2.0 / per_condition_s), 5000, 10000);
  const v1::EvaluateConditionsRequest batch = test::ExampleBatch(n);
  client::ClientOptions one_chunk = server.ClientOptionsFor();
  one_chunk.chunk_size = n;
  client::GraspClient batch_client(one_chunk);
  v1::EvaluateConditionsResponse response;
  auto call = std::async(std::launch::async,
                         [&] { return batch_client.EvaluateConditions(batch, &response); });
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  ASSERT_EQ(call.wait_for(std::chrono::seconds(0)), std::future_status::timeout)
      << "the batch finished before SIGTERM (n = " << n << "): " << call.get().error_message();
  server.Signal(SIGTERM);
  const grpc::Status status = call.get();
  ASSERT_TRUE(status.ok()) << status.error_message();
  EXPECT_EQ(response.results_size(), n);
  EXPECT_EQ(response.summary().solved_count(), n);
  EXPECT_EQ(server.Wait(std::chrono::seconds(30)), std::optional<int>(0));
}

TEST(ServerProcess, DrainingReportsNotServingAndThenRefusesCalls) {
  test::ServerProcess server({"--shutdown-delay", "1.5"});
  client::ClientOptions options = server.ClientOptionsFor();
  options.max_attempts = 1;
  client::GraspClient client(options);
  ASSERT_TRUE(test::WaitHealthy(client));
  server.Signal(SIGTERM);
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  bool serving = true;
  ASSERT_TRUE(client.CheckHealth("", &serving).ok());
  EXPECT_FALSE(serving);
  EXPECT_EQ(server.Wait(std::chrono::seconds(20)), std::optional<int>(0));
  v1::PredictGraspRequest predict;
  *predict.mutable_condition() = test::ExampleConditionMessage();
  v1::PredictGraspResponse response;
  EXPECT_EQ(client.PredictGrasp(predict, &response).error_code(), grpc::StatusCode::UNAVAILABLE);
}

TEST(ServerProcess, ClientResultsEqualTheInProcessEvaluation) {
  test::ServerProcess server;
  client::GraspClient client(server.ClientOptionsFor());
  ASSERT_TRUE(test::WaitHealthy(client));
  const v1::EvaluateConditionsRequest batch = test::ExampleBatch(50);
  v1::EvaluateConditionsResponse remote;
  ASSERT_TRUE(client.EvaluateConditions(batch, &remote).ok());
  server::ThreadPool pool(1);
  const server::BatchOutcome local = server::EvaluateBatch(batch, pool, [] { return false; });
  EXPECT_TRUE(MessageDifferencer::Equals(remote, local.response));
}

}  // namespace
}  // namespace grasp

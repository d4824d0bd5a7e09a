// What operators see of a running grasp-server: reflection (for grpcurl) and Prometheus metrics.
#include <netinet/in.h>
#include <sys/socket.h>

#include <unistd.h>

#include <csignal>
#include <cstdio>
#include <cstring>
#include <string>

#include <gtest/gtest.h>

#include "grpc/reflection/v1alpha/reflection.grpc.pb.h"
#include "tests/support/example_requests.h"
#include "tests/support/free_port.h"
#include "tests/support/server_process.h"

namespace grasp {
namespace {

namespace reflection = grpc::reflection::v1alpha;

std::vector<std::string> ListServices(const std::string& address) {
  auto stub = reflection::ServerReflection::NewStub(
      grpc::CreateChannel(address, grpc::InsecureChannelCredentials()));
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(10));
  auto stream = stub->ServerReflectionInfo(&context);
  reflection::ServerReflectionRequest request;
  request.set_list_services("");
  std::vector<std::string> names;
  if (!stream->Write(request)) return names;
  stream->WritesDone();
  reflection::ServerReflectionResponse response;
  while (stream->Read(&response)) {
    for (const auto& s : response.list_services_response().service()) names.push_back(s.name());
  }
  stream->Finish();
  return names;
}

TEST(Observability, ReflectionListsTheServiceAndCanBeSwitchedOff) {
  test::ServerProcess server;
  client::GraspClient client(server.ClientOptionsFor());
  ASSERT_TRUE(test::WaitHealthy(client));
  const auto names = ListServices(server.address());
  EXPECT_NE(std::find(names.begin(), names.end(), "grasp.v1.GraspService"), names.end());
  EXPECT_NE(std::find(names.begin(), names.end(), "grpc.health.v1.Health"), names.end());

  test::ServerProcess quiet({"--reflection", "false"});
  client::GraspClient quiet_client(quiet.ClientOptionsFor());
  ASSERT_TRUE(test::WaitHealthy(quiet_client));
  EXPECT_TRUE(ListServices(quiet.address()).empty());
}

std::string Scrape(int metrics_port) {
  const std::string command = "curl -sf http://127.0.0.1:" + std::to_string(metrics_port) + "/metrics";
  std::string text;
  FILE* pipe = ::popen(command.c_str(), "r");
  char buffer[4096];
  while (size_t n = std::fread(buffer, 1, sizeof buffer, pipe)) text.append(buffer, n);
  EXPECT_EQ(::pclose(pipe), 0) << command;
  return text;
}

// With stderr a pipe nobody reads, the log fills the pipe (64 KiB) and then its queue: the
// service keeps answering, drops the oldest lines and counts them, and still stops at SIGTERM.
// Before the log was asynchronous, calls hung after about 64 KiB of log while health said SERVING.
TEST(Observability, ALogNobodyReadsNeverStallsTheService) {
  int log_pipe[2];
  ASSERT_EQ(::pipe(log_pipe), 0);
  const int metrics_port = test::FreePort();
  test::ServerProcess server({"--metrics-address", "127.0.0.1:" + std::to_string(metrics_port), "--log-level",
                              "info", "--log-queue-lines", "64"},
                             0, log_pipe[1]);
  ::close(log_pipe[1]);  // the read end stays open and is never read
  client::ClientOptions options = server.ClientOptionsFor();
  options.deadline = std::chrono::seconds(10);
  client::GraspClient client(options);
  ASSERT_TRUE(test::WaitHealthy(client));
  // Each call logs a line of about 100 bytes: 1,500 of them are well over the pipe and the queue.
  v1::PredictGraspRequest request;
  *request.mutable_condition() = test::ExampleConditionMessage();
  int failed = 0;
  for (int i = 0; i < 1500; ++i) {
    v1::PredictGraspResponse response;
    if (!client.PredictGrasp(request, &response).ok() && ++failed >= 3) break;  // stalled: stop early
  }
  EXPECT_EQ(failed, 0);
  const std::string text = Scrape(metrics_port);
  const std::string sample = "\ngrasp_log_lines_dropped_total ";  // the sample, not its # HELP line
  const std::size_t at = text.find(sample);
  ASSERT_NE(at, std::string::npos) << text;
  const double dropped = std::stod(text.substr(at + sample.size()));
  EXPECT_GT(dropped, 0.0);
  EXPECT_LT(dropped, 1500.0);
  server.Signal(SIGTERM);
  EXPECT_EQ(server.Wait(std::chrono::seconds(15)), 0);  // leaves without the lines nobody read
  ::close(log_pipe[0]);
}

TEST(Observability, MetricsCountCallsErrorsAndConditions) {
  const int metrics_port = test::FreePort();
  test::ServerProcess server({"--metrics-address", "127.0.0.1:" + std::to_string(metrics_port)});
  client::GraspClient client(server.ClientOptionsFor());
  ASSERT_TRUE(test::WaitHealthy(client));
  v1::EvaluateConditionsResponse response;
  ASSERT_TRUE(client.EvaluateConditions(test::ExampleBatch(7), &response).ok());
  v1::PredictGraspResponse predicted;
  EXPECT_FALSE(client.PredictGrasp(v1::PredictGraspRequest(), &predicted).ok());
  const std::string text = Scrape(metrics_port);
  EXPECT_NE(text.find("\ngrasp_log_lines_dropped_total 0\n"), std::string::npos) << text;
  EXPECT_NE(text.find(R"(grasp_rpc_calls_total{code="0",method="EvaluateConditions"} 1)"), std::string::npos) << text;
  EXPECT_NE(text.find(R"(grasp_rpc_calls_total{code="3",method="PredictGrasp"} 1)"), std::string::npos) << text;
  EXPECT_NE(text.find("grasp_conditions_solved_total 7"), std::string::npos) << text;
  EXPECT_NE(text.find(R"(grasp_rpc_latency_seconds_count{method="EvaluateConditions"} 1)"), std::string::npos);
}

}  // namespace
}  // namespace grasp

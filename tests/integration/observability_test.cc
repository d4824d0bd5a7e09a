// What operators see of a running grasp-server: reflection (for grpcurl) and Prometheus metrics.
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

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
  const std::string command =
      "curl -sf http://127.0.0.1:" + std::to_string(metrics_port) + "/metrics";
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
  test::ServerProcess server({"--metrics-address", "127.0.0.1:" + std::to_string(metrics_port),
                              "--log-level", "info", "--log-queue-lines", "64"},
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
    if (!client.PredictGrasp(request, &response).ok() && ++failed >= 3)
      break;  // stalled: stop early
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

// A TCP connection to the metrics port that sends `prefix` and then nothing; its descriptor.
int SlowMetricsClient(int port, const std::string& prefix) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_port = htons(static_cast<uint16_t>(port));
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  EXPECT_EQ(::connect(fd, reinterpret_cast<sockaddr*>(&address), sizeof address), 0);
  if (!prefix.empty()) {
    EXPECT_EQ(::send(fd, prefix.data(), prefix.size(), 0), static_cast<ssize_t>(prefix.size()));
  }
  return fd;
}

using Clock = std::chrono::steady_clock;

double SecondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// The seconds a whole scrape took, or -1 when curl failed or gave up after `max_s`.
double TimedScrape(int port, double max_s) {
  const std::string command = "curl -sf -o /dev/null -m " + std::to_string(max_s) +
                              " http://127.0.0.1:" + std::to_string(port) + "/metrics";
  const auto start = Clock::now();
  const int status = std::system(command.c_str());
  const double took = SecondsSince(start);
  return status == 0 ? took : -1.0;
}

// Waits until the server closes `fd` (end of file or a reset) and returns when that was, in
// seconds after `opened`; -1 when it is still open `max_s` after.
double ClosedAfter(int fd, Clock::time_point opened, double max_s) {
  char buffer[512];
  while (SecondsSince(opened) < max_s) {
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, 20) > 0 && ::recv(fd, buffer, sizeof buffer, 0) <= 0)
      return SecondsSince(opened);
  }
  return -1.0;
}

// Issue 15 item 10: civetweb's defaults in prometheus-cpp (2 workers, a 30 s request timeout) let
// two clients that connected and sent nothing block every scrape. With 8 workers and a 2 s
// request timeout (server/metrics_exposer.h), slow clients neither block a scrape nor hold a
// worker for longer than the timeout.
TEST(Observability, SlowMetricsClientsDoNotBlockAScrape) {
  const int metrics_port = test::FreePort();
  test::ServerProcess server({"--metrics-address", "127.0.0.1:" + std::to_string(metrics_port)});
  client::GraspClient client(server.ClientOptionsFor());
  ASSERT_TRUE(test::WaitHealthy(client));
  const double unloaded = TimedScrape(metrics_port, 2.0);
  ASSERT_GE(unloaded, 0.0) << "the metrics endpoint does not answer";

  // Two that send nothing and two that stop in the middle of their request headers.
  const auto opened = Clock::now();
  std::vector<int> slow;
  for (const char* prefix : {"", "", "GET /metrics HTTP/1.1\r\nHost: 127.0.0.1\r\n", "GET /met"}) {
    slow.push_back(SlowMetricsClient(metrics_port, prefix));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(200));  // accepted, each holding a worker
  const double beside_four = TimedScrape(metrics_port, 2.0);
  EXPECT_GE(beside_four, 0.0) << "a scrape beside 4 slow clients failed or took over 2 s";
  // Each is dropped after the request timeout (2 s), not civetweb's default 30 s.
  double last_closed = 0.0;
  for (int fd : slow) {
    const double closed = ClosedAfter(fd, opened, 10.0);
    EXPECT_GE(closed, 1.5);
    EXPECT_LT(closed, 4.0);
    last_closed = std::max(last_closed, closed);
    ::close(fd);
  }

  // More slow clients than workers (12 > 8): a scrape waits, but only until the first of them
  // times out.
  const auto flood_opened = Clock::now();
  std::vector<int> flood;
  for (int i = 0; i < 12; ++i) flood.push_back(SlowMetricsClient(metrics_port, ""));
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  const double beside_twelve = TimedScrape(metrics_port, 8.0);
  EXPECT_GE(beside_twelve, 0.0) << "a scrape beside 12 slow clients failed or took over 8 s";
  EXPECT_LT(SecondsSince(flood_opened), 5.0);
  for (int fd : flood) ::close(fd);
  std::printf(
      "metrics: a scrape took %.3f s alone, %.3f s beside 4 slow clients (all closed by the server "
      "%.2f s "
      "after they connected), %.3f s beside 12\n",
      unloaded, beside_four, last_closed, beside_twelve);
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
  EXPECT_NE(text.find(R"(grasp_rpc_calls_total{code="0",method="EvaluateConditions"} 1)"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find(R"(grasp_rpc_calls_total{code="3",method="PredictGrasp"} 1)"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("grasp_conditions_solved_total 7"), std::string::npos) << text;
  EXPECT_NE(text.find(R"(grasp_rpc_latency_seconds_count{method="EvaluateConditions"} 1)"),
            std::string::npos);
}

}  // namespace
}  // namespace grasp

// What operators see of a running grasp-server: reflection (for grpcurl) and Prometheus metrics.
#include <netinet/in.h>
#include <sys/socket.h>

#include <cstdio>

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

TEST(Observability, MetricsCountCallsErrorsAndConditions) {
  const int metrics_port = test::FreePort();
  test::ServerProcess server({"--metrics-address", "127.0.0.1:" + std::to_string(metrics_port)});
  client::GraspClient client(server.ClientOptionsFor());
  ASSERT_TRUE(test::WaitHealthy(client));
  v1::EvaluateConditionsResponse response;
  ASSERT_TRUE(client.EvaluateConditions(test::ExampleBatch(7), &response).ok());
  v1::PredictGraspResponse predicted;
  EXPECT_FALSE(client.PredictGrasp(v1::PredictGraspRequest(), &predicted).ok());
  const std::string command = "curl -sf http://127.0.0.1:" + std::to_string(metrics_port) + "/metrics";
  std::string text;
  FILE* pipe = ::popen(command.c_str(), "r");
  char buffer[4096];
  while (size_t n = std::fread(buffer, 1, sizeof buffer, pipe)) text.append(buffer, n);
  ASSERT_EQ(::pclose(pipe), 0) << command;
  EXPECT_NE(text.find(R"(grasp_rpc_calls_total{code="0",method="EvaluateConditions"} 1)"), std::string::npos) << text;
  EXPECT_NE(text.find(R"(grasp_rpc_calls_total{code="3",method="PredictGrasp"} 1)"), std::string::npos) << text;
  EXPECT_NE(text.find("grasp_conditions_solved_total 7"), std::string::npos) << text;
  EXPECT_NE(text.find(R"(grasp_rpc_latency_seconds_count{method="EvaluateConditions"} 1)"), std::string::npos);
}

}  // namespace
}  // namespace grasp

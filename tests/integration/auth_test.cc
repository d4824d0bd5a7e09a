// Bearer-token authentication: checked on every grasp.v1 call, not on the health service.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "server/error_status.h"
#include "tests/support/example_requests.h"
#include "tests/support/server_process.h"

namespace grasp {
namespace {

grpc::Status Predict(const test::ServerProcess& server, const std::string& token) {
  client::ClientOptions options = server.ClientOptionsFor();
  options.bearer_token = token;
  options.max_attempts = 20;
  client::GraspClient client(options);
  v1::PredictGraspRequest request;
  *request.mutable_condition() = test::ExampleConditionMessage();
  v1::PredictGraspResponse response;
  return client.PredictGrasp(request, &response);
}

TEST(BearerToken, MissingOrWrongTokenIsUnauthenticatedAndHealthStaysOpen) {
  const auto file =
      std::filesystem::temp_directory_path() / ("grasp-token-" + std::to_string(::getpid()));
  std::ofstream(file) << "s3cret-token-for-tests\n";
  test::ServerProcess server({"--auth-token-file", file.string()});
  client::GraspClient anonymous(server.ClientOptionsFor());
  ASSERT_TRUE(test::WaitHealthy(anonymous));  // probes need no token
  EXPECT_TRUE(Predict(server, "s3cret-token-for-tests").ok());
  const grpc::Status missing = Predict(server, "");
  EXPECT_EQ(missing.error_code(), grpc::StatusCode::UNAUTHENTICATED);
  ASSERT_TRUE(server::ErrorInfoOf(missing).has_value()) << "an ErrorInfo says why, for programs";
  EXPECT_EQ(server::ErrorInfoOf(missing)->reason(), "TOKEN_MISSING");
  const grpc::Status wrong = Predict(server, "s3cret-token-for-test");
  EXPECT_EQ(wrong.error_code(), grpc::StatusCode::UNAUTHENTICATED);
  ASSERT_TRUE(server::ErrorInfoOf(wrong).has_value());
  EXPECT_EQ(server::ErrorInfoOf(wrong)->reason(), "TOKEN_INVALID");
  EXPECT_EQ(Predict(server, "s3cret-token-for-tests!").error_code(),
            grpc::StatusCode::UNAUTHENTICATED);
  v1::EvaluateConditionsResponse response;
  EXPECT_EQ(anonymous.EvaluateConditions(test::ExampleBatch(2), &response).error_code(),
            grpc::StatusCode::UNAUTHENTICATED);
  std::filesystem::remove(file);
}

}  // namespace
}  // namespace grasp

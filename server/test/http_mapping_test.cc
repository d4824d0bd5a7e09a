#include "server/http_mapping.h"

#include <gmock/gmock.h>
#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>
#include <stdexcept>

#include "grasp/v1/grasp_service.pb.h"
#include "server/error_status.h"

namespace grasp::server {
namespace {

using ::testing::HasSubstr;

google::protobuf::Struct Parsed(const std::string& json) {
  google::protobuf::Struct object;
  EXPECT_TRUE(google::protobuf::util::JsonStringToMessage(json, &object).ok()) << json;
  return object;
}

TEST(HttpMapping, StatusCodesFollowTheStandardMapping) {
  using grpc::StatusCode;
  const std::pair<StatusCode, int> expected[] = {{StatusCode::OK, 200},
                                                 {StatusCode::CANCELLED, 499},
                                                 {StatusCode::UNKNOWN, 500},
                                                 {StatusCode::INVALID_ARGUMENT, 400},
                                                 {StatusCode::DEADLINE_EXCEEDED, 504},
                                                 {StatusCode::NOT_FOUND, 404},
                                                 {StatusCode::ALREADY_EXISTS, 409},
                                                 {StatusCode::PERMISSION_DENIED, 403},
                                                 {StatusCode::RESOURCE_EXHAUSTED, 429},
                                                 {StatusCode::FAILED_PRECONDITION, 400},
                                                 {StatusCode::ABORTED, 409},
                                                 {StatusCode::OUT_OF_RANGE, 400},
                                                 {StatusCode::UNIMPLEMENTED, 501},
                                                 {StatusCode::INTERNAL, 500},
                                                 {StatusCode::UNAVAILABLE, 503},
                                                 {StatusCode::DATA_LOSS, 500},
                                                 {StatusCode::UNAUTHENTICATED, 401}};
  for (const auto& [code, http] : expected)
    EXPECT_EQ(HttpStatusOf(code), http) << "gRPC code " << code;
}

// The JSON error is google.rpc.Status: code, message, and each detail with its @type.
TEST(HttpMapping, ErrorBodyCarriesTheStatusAndItsDetails) {
  const grpc::Status status =
      InvalidArgumentStatus({{"condition.contacts[1].normal", "must be a unit vector"}});
  const google::protobuf::Struct body = Parsed(ErrorBodyJson(status));
  EXPECT_EQ(body.fields().at("code").number_value(), 3);
  EXPECT_EQ(body.fields().at("message").string_value(), status.error_message());
  const auto& details = body.fields().at("details").list_value();
  ASSERT_EQ(details.values_size(), 2);
  const auto& info = details.values(0).struct_value().fields();
  EXPECT_EQ(info.at("@type").string_value(), "type.googleapis.com/google.rpc.ErrorInfo");
  EXPECT_EQ(info.at("reason").string_value(), "INVALID_FIELDS");
  EXPECT_EQ(info.at("domain").string_value(), "grasp.v1");
  const auto& bad = details.values(1).struct_value().fields();
  EXPECT_EQ(bad.at("@type").string_value(), "type.googleapis.com/google.rpc.BadRequest");
  const auto& violation = bad.at("fieldViolations").list_value().values(0).struct_value().fields();
  EXPECT_EQ(violation.at("field").string_value(), "condition.contacts[1].normal");
  EXPECT_EQ(violation.at("description").string_value(), "must be a unit vector");

  const grpc::Status busy =
      ErrorStatus(grpc::StatusCode::RESOURCE_EXHAUSTED, "server busy", error_reason::kServerBusy,
                  {{"limit", "10"}}, std::chrono::milliseconds(100));
  const google::protobuf::Struct refused = Parsed(ErrorBodyJson(busy));
  const auto& retry = refused.fields().at("details").list_value().values(1).struct_value().fields();
  EXPECT_EQ(retry.at("@type").string_value(), "type.googleapis.com/google.rpc.RetryInfo");
  EXPECT_EQ(retry.at("retryDelay").string_value(), "0.100s");
  // A status without details still has the shape.
  const google::protobuf::Struct bare =
      Parsed(ErrorBodyJson(grpc::Status(grpc::StatusCode::UNAVAILABLE, "gone")));
  EXPECT_EQ(bare.fields().at("code").number_value(), 14);
  EXPECT_EQ(bare.fields().at("details").list_value().values_size(), 0);
}

TEST(HttpMapping, TimeoutsComeFromTheGrpcTimeoutHeaderOrTheQuery) {
  using std::chrono::nanoseconds;
  EXPECT_EQ(RequestTimeout("", ""), std::nullopt);
  EXPECT_EQ(RequestTimeout("10S", ""), nanoseconds(10'000'000'000));
  EXPECT_EQ(RequestTimeout("500m", ""), nanoseconds(500'000'000));
  EXPECT_EQ(RequestTimeout("2M", ""), nanoseconds(120'000'000'000));
  EXPECT_EQ(RequestTimeout("7n", ""), nanoseconds(7));
  EXPECT_EQ(RequestTimeout("", "2.5s"), nanoseconds(2'500'000'000));
  EXPECT_EQ(RequestTimeout("1S", "9s"), nanoseconds(1'000'000'000)) << "the header wins";
  for (const char* bad : {"10", "S", "abcS", "123456789S", "10x", "-1S", "1.5S"}) {
    EXPECT_THROW(RequestTimeout(bad, ""), std::invalid_argument) << bad;
  }
  for (const char* bad : {"10", "s", "-1s", "1e3s", "1..s", "nans"}) {
    EXPECT_THROW(RequestTimeout("", bad), std::invalid_argument) << bad;
  }
  try {
    RequestTimeout("soon", "");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("\"soon\""));
  }
}

TEST(HttpMapping, RetryAfterIsWholeSecondsAtLeastOne) {
  EXPECT_EQ(RetryAfterSeconds("100"), "1");
  EXPECT_EQ(RetryAfterSeconds("1000"), "1");
  EXPECT_EQ(RetryAfterSeconds("1001"), "2");
  EXPECT_EQ(RetryAfterSeconds("0"), "1");
}

// Every RPC has one route, and the rules grpc-gateway would read are the ones served
// (deploy/grpc-gateway/http-rules.yaml is HttpRulesYaml()'s text).
TEST(HttpMapping, EveryMethodHasOneRouteAndTheCheckedInRulesAreThem) {
  const auto* service = &GraspServiceDescriptor();
  ASSERT_EQ(GraspHttpRoutes().size(), static_cast<size_t>(service->method_count()));
  for (const HttpRoute& route : GraspHttpRoutes()) {
    EXPECT_NE(service->FindMethodByName(std::string(route.method)), nullptr) << route.method;
    EXPECT_EQ(route.path.rfind("/v1/grasp:", 0), 0u) << route.path;
  }
  std::ifstream in(std::string(GRASP_SOURCE_DIR) + "/deploy/grpc-gateway/http-rules.yaml");
  ASSERT_TRUE(in) << "deploy/grpc-gateway/http-rules.yaml is missing";
  std::stringstream text;
  text << in.rdbuf();
  EXPECT_EQ(text.str(), HttpRulesYaml())
      << "regenerate it: grasp-server --print-http-rules > deploy/grpc-gateway/http-rules.yaml";
}

}  // namespace
}  // namespace grasp::server

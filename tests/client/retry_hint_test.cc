// The client reads a busy server's retry hint: RetryInfo first, then the trailers.
#include "client/cpp/retry_hint.h"

#include <gtest/gtest.h>

#include <map>
#include <string>

#include "grasp/v1/errors.pb.h"

namespace grasp::client {
namespace {

grpc::Status WithRetryInfo(
    long ms, const std::string& type_url = "type.googleapis.com/google.rpc.RetryInfo") {
  v1::RetryInfo retry;
  retry.mutable_retry_delay()->set_seconds(ms / 1000);
  retry.mutable_retry_delay()->set_nanos(static_cast<int>(ms % 1000) * 1000000);
  v1::RpcStatus details;
  details.add_details()->PackFrom(v1::ErrorInfo());
  google::protobuf::Any* any = details.add_details();
  any->set_type_url(type_url);
  any->set_value(retry.SerializeAsString());
  return grpc::Status(grpc::StatusCode::RESOURCE_EXHAUSTED, "busy", details.SerializeAsString());
}

TEST(RetryHint, RetryInfoFirstThenThePushbackTrailerThenTheOldOne) {
  const std::string pushback = "grpc-retry-pushback-ms", after = "grasp-retry-after-ms";
  const std::string v250 = "250", v100 = "100", junk = "12x";
  std::multimap<grpc::string_ref, grpc::string_ref> trailers;
  EXPECT_EQ(RetryHint(WithRetryInfo(1250), trailers), std::chrono::milliseconds(1250));
  const grpc::Status plain(grpc::StatusCode::RESOURCE_EXHAUSTED, "message too large");
  EXPECT_FALSE(RetryHint(plain, trailers).has_value())
      << "gRPC's own RESOURCE_EXHAUSTED asks for nothing";
  trailers.emplace(after, v100);
  EXPECT_EQ(RetryHint(plain, trailers), std::chrono::milliseconds(100));
  trailers.emplace(pushback, v250);
  EXPECT_EQ(RetryHint(plain, trailers), std::chrono::milliseconds(250));
  EXPECT_EQ(RetryHint(WithRetryInfo(1250), trailers), std::chrono::milliseconds(1250));
  std::multimap<grpc::string_ref, grpc::string_ref> bad{{pushback, junk}};
  EXPECT_FALSE(RetryHint(plain, bad).has_value());
  EXPECT_FALSE(RetryHint(WithRetryInfo(500, "type.googleapis.com/some.Other"), {}).has_value());
}

}  // namespace
}  // namespace grasp::client

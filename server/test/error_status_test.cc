#include "server/error_status.h"

#include <gtest/gtest.h>

#include <chrono>
#include <optional>
#include <string>

namespace grasp::server {
namespace {

FieldViolations ManyViolations(int count, size_t description_bytes) {
  FieldViolations violations;
  for (int i = 0; i < count; ++i) {
    violations.push_back(
        {"free_joints[" + std::to_string(i) + "]", std::string(description_bytes, 'x')});
  }
  return violations;
}

TEST(InvalidArgumentStatus, FewViolationsAreListedInFull) {
  const grpc::Status status = InvalidArgumentStatus(ManyViolations(3, 20));
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  const v1::BadRequest details = BadRequestOf(status);
  ASSERT_EQ(details.field_violations_size(), 3);
  EXPECT_EQ(details.field_violations(2).field(), "free_joints[2]");
  EXPECT_EQ(details.field_violations(2).description(), std::string(20, 'x'));
  EXPECT_EQ(status.error_message().find("more"), std::string::npos);
}

// Every status carries an ErrorInfo (AIP-193) packed under google.rpc's type URL, so that standard
// error-details decoders read it; a busy refusal also a RetryInfo.
TEST(ErrorStatus, CarriesAnErrorInfoAndARetryInfoUnderGoogleRpcTypeUrls) {
  const grpc::Status busy =
      ErrorStatus(grpc::StatusCode::RESOURCE_EXHAUSTED, "server busy", error_reason::kServerBusy,
                  {{"limit", "20000"}}, std::chrono::milliseconds(1250));
  EXPECT_EQ(busy.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_EQ(busy.error_message(), "server busy");
  v1::RpcStatus details;
  ASSERT_TRUE(details.ParseFromString(busy.error_details()));
  EXPECT_EQ(details.code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  ASSERT_EQ(details.details_size(), 2);
  EXPECT_EQ(details.details(0).type_url(), "type.googleapis.com/google.rpc.ErrorInfo");
  EXPECT_EQ(details.details(1).type_url(), "type.googleapis.com/google.rpc.RetryInfo");
  const std::optional<v1::ErrorInfo> info = ErrorInfoOf(busy);
  ASSERT_TRUE(info.has_value());
  EXPECT_EQ(info->reason(), "SERVER_BUSY");
  EXPECT_EQ(info->domain(), "grasp.v1");
  EXPECT_EQ(info->metadata().at("limit"), "20000");
  EXPECT_EQ(RetryDelayOf(busy), std::chrono::milliseconds(1250));

  const grpc::Status internal =
      ErrorStatus(grpc::StatusCode::INTERNAL, "boom", error_reason::kInternalError);
  EXPECT_EQ(ErrorInfoOf(internal)->reason(), "INTERNAL_ERROR");
  EXPECT_FALSE(RetryDelayOf(internal).has_value());
  EXPECT_FALSE(ErrorInfoOf(grpc::Status(grpc::StatusCode::INTERNAL, "no details")).has_value());
}

TEST(InvalidArgumentStatus, CarriesAnErrorInfoWithTheCountBesideTheBadRequest) {
  const grpc::Status status = InvalidArgumentStatus(ManyViolations(30, 10));
  const std::optional<v1::ErrorInfo> info = ErrorInfoOf(status);
  ASSERT_TRUE(info.has_value());
  EXPECT_EQ(info->reason(), "INVALID_FIELDS");
  EXPECT_EQ(info->metadata().at("violations"), "30");
  v1::RpcStatus details;
  ASSERT_TRUE(details.ParseFromString(status.error_details()));
  ASSERT_EQ(details.details_size(), 2);
  EXPECT_EQ(details.details(1).type_url(), "type.googleapis.com/google.rpc.BadRequest");
  EXPECT_EQ(BadRequestOf(status).field_violations_size(),
            static_cast<int>(kMaxDetailedViolations) + 1);
}

// A BadRequest packed as grasp.v1's own type (older servers) still decodes.
TEST(InvalidArgumentStatus, ABadRequestUnderTheOldTypeUrlStillDecodes) {
  v1::BadRequest bad;
  bad.add_field_violations()->set_field("contacts");
  v1::RpcStatus details;
  details.add_details()->PackFrom(bad);
  const grpc::Status status(grpc::StatusCode::INVALID_ARGUMENT, "x", details.SerializeAsString());
  ASSERT_EQ(BadRequestOf(status).field_violations_size(), 1);
  EXPECT_EQ(BadRequestOf(status).field_violations(0).field(), "contacts");
}

TEST(InvalidArgumentStatus, AMillionViolationsStayWithinTheStatusBound) {
  const grpc::Status status = InvalidArgumentStatus(ManyViolations(1000000, 10));
  EXPECT_LE(status.error_message().size() + status.error_details().size(), kMaxStatusBytes);
  const v1::BadRequest details = BadRequestOf(status);
  ASSERT_EQ(details.field_violations_size(), static_cast<int>(kMaxDetailedViolations) + 1);
  const v1::FieldViolation& rest = details.field_violations(details.field_violations_size() - 1);
  EXPECT_EQ(rest.field(), "");
  EXPECT_EQ(rest.description(), "and " + std::to_string(1000000 - kMaxDetailedViolations) +
                                    " more violations, not listed");
  EXPECT_NE(status.error_message().find("and 999995 more"), std::string::npos)
      << status.error_message();
}

TEST(InvalidArgumentStatus, LongFieldsAndDescriptionsAreCutButStillCounted) {
  FieldViolations violations = ManyViolations(30, 100000);
  violations[0].field = std::string(100000, 'f');
  const grpc::Status status = InvalidArgumentStatus(violations);
  EXPECT_LE(status.error_message().size() + status.error_details().size(), kMaxStatusBytes);
  EXPECT_LE(status.error_message().size(), kMaxStatusMessageBytes);
  const v1::BadRequest details = BadRequestOf(status);
  ASSERT_GE(details.field_violations_size(), 2);
  EXPECT_LE(details.field_violations(0).description().size(), kMaxViolationBytes);
  EXPECT_EQ(details.field_violations(0).description().substr(kMaxViolationBytes - 3), "...");
  // Whatever did not fit is counted in the last entry.
  const int listed = details.field_violations_size() - 1;
  EXPECT_EQ(details.field_violations(listed).description(),
            "and " + std::to_string(30 - listed) + " more violations, not listed");
}

TEST(InvalidArgumentStatus, CutsNeverSplitAUtf8Character) {
  std::string description;
  for (int i = 0; i < 200; ++i) description += "\u00b5";  // two bytes each
  const grpc::Status status = InvalidArgumentStatus({{"f", description}});
  const v1::BadRequest details = BadRequestOf(status);
  const std::string& cut = details.field_violations(0).description();
  ASSERT_LE(cut.size(), kMaxViolationBytes);
  const std::string body = cut.substr(0, cut.size() - 3);
  EXPECT_EQ(body.size() % 2, 0u) << "a multi-byte character was split";
}

}  // namespace
}  // namespace grasp::server

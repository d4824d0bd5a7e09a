#include "server/error_status.h"

#include <string>

#include <gtest/gtest.h>

namespace grasp::server {
namespace {

FieldViolations ManyViolations(int count, size_t description_bytes) {
  FieldViolations violations;
  for (int i = 0; i < count; ++i) {
    violations.push_back({"free_joints[" + std::to_string(i) + "]", std::string(description_bytes, 'x')});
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

TEST(InvalidArgumentStatus, AMillionViolationsStayWithinTheStatusBound) {
  const grpc::Status status = InvalidArgumentStatus(ManyViolations(1000000, 10));
  EXPECT_LE(status.error_message().size() + status.error_details().size(), kMaxStatusBytes);
  const v1::BadRequest details = BadRequestOf(status);
  ASSERT_EQ(details.field_violations_size(), static_cast<int>(kMaxDetailedViolations) + 1);
  const v1::FieldViolation& rest = details.field_violations(details.field_violations_size() - 1);
  EXPECT_EQ(rest.field(), "");
  EXPECT_EQ(rest.description(), "and " + std::to_string(1000000 - kMaxDetailedViolations) + " more violations, not listed");
  EXPECT_NE(status.error_message().find("and 999995 more"), std::string::npos) << status.error_message();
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

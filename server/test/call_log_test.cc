#include "server/call_log.h"

#include <gtest/gtest.h>

namespace grasp::server {
namespace {

TEST(CallLog, TextIsKeyValueAndJsonIsEscaped) {
  const std::vector<LogField> fields = {{"method", "PredictGrasp"},
                                        {"conditions", "3", false},
                                        {"message", "bad \"normal\"\n at contacts[1]"}};
  EXPECT_EQ(FormatEvent(LogFormat::kText, "call", fields),
            R"(call method=PredictGrasp conditions=3 message="bad \"normal\"\n at contacts[1]")");
  EXPECT_EQ(
      FormatEvent(LogFormat::kJson, "call", fields),
      R"("event":"call","method":"PredictGrasp","conditions":3,"message":"bad \"normal\"\n at contacts[1]")");
}

}  // namespace
}  // namespace grasp::server

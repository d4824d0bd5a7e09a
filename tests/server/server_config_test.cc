#include "server/server_config.h"

#include <map>

#include <gtest/gtest.h>

namespace grasp::server {
namespace {

ParsedConfig Parse(std::vector<std::string> args, std::map<std::string, std::string> env = {}) {
  return ParseServerConfig(args, [&](const std::string& name) -> std::optional<std::string> {
    const auto it = env.find(name);
    if (it == env.end()) return std::nullopt;
    return it->second;
  });
}

TEST(ServerConfig, DefaultsAreSafeForALaptop) {
  const auto c = std::get<ServerConfig>(Parse({}));
  EXPECT_EQ(c.address, "127.0.0.1:50051");  // loopback unless told otherwise
  EXPECT_EQ(c.max_batch, 10000);
  EXPECT_EQ(c.max_in_flight, 20000);
  EXPECT_TRUE(c.reflection);
  EXPECT_EQ(c.log_format, LogFormat::kText);
}

TEST(ServerConfig, FlagsOverrideTheEnvironment) {
  const auto c = std::get<ServerConfig>(
      Parse({"--address", "0.0.0.0:7000", "--max-batch=50", "--log-format", "json", "--reflection", "false"},
            {{"GRASP_ADDRESS", "127.0.0.1:1"}, {"GRASP_THREADS", "3"}, {"GRASP_MAX_BATCH", "20"}}));
  EXPECT_EQ(c.address, "0.0.0.0:7000");
  EXPECT_EQ(c.threads, 3);
  EXPECT_EQ(c.max_batch, 50);
  EXPECT_EQ(c.log_format, LogFormat::kJson);
  EXPECT_FALSE(c.reflection);
}

TEST(ServerConfig, BadValuesAreErrorsThatNameTheFlag) {
  EXPECT_NE(std::get<std::string>(Parse({"--threads", "many"})).find("--threads"), std::string::npos);
  EXPECT_NE(std::get<std::string>(Parse({"--bogus", "1"})).find("unknown flag --bogus"), std::string::npos);
  EXPECT_NE(std::get<std::string>(Parse({}, {{"GRASP_LOG_LEVEL", "loud"}})).find("GRASP_LOG_LEVEL"),
            std::string::npos);
  EXPECT_TRUE(std::holds_alternative<std::string>(Parse({"--max-batch"})));
  EXPECT_TRUE(std::holds_alternative<HelpRequested>(Parse({"--help"})));
  EXPECT_EQ(std::get<ServerConfig>(Parse({"--max-in-flight", "50000"})).max_in_flight, 50000);
  const std::string too_small = std::get<std::string>(Parse({"--max-batch", "500", "--max-in-flight", "100"}));
  EXPECT_NE(too_small.find("--max-in-flight (100) must be at least --max-batch (500)"), std::string::npos) << too_small;
  EXPECT_NE(ServerUsage().find("GRASP_MAX_BATCH"), std::string::npos);
}

}  // namespace
}  // namespace grasp::server

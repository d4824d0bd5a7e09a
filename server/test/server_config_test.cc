#include "server/server_config.h"

#include <gtest/gtest.h>

#include <map>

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
      Parse({"--address", "0.0.0.0:7000", "--max-batch=50", "--log-format", "json", "--reflection",
             "false"},
            {{"GRASP_ADDRESS", "127.0.0.1:1"}, {"GRASP_THREADS", "3"}, {"GRASP_MAX_BATCH", "20"}}));
  EXPECT_EQ(c.address, "0.0.0.0:7000");
  EXPECT_EQ(c.threads, 3);
  EXPECT_EQ(c.max_batch, 50);
  EXPECT_EQ(c.log_format, LogFormat::kJson);
  EXPECT_FALSE(c.reflection);
}

TEST(ServerConfig, BadValuesAreErrorsThatNameTheFlag) {
  EXPECT_NE(std::get<std::string>(Parse({"--threads", "many"})).find("--threads"),
            std::string::npos);
  EXPECT_NE(std::get<std::string>(Parse({"--bogus", "1"})).find("not expected"), std::string::npos);
  EXPECT_NE(std::get<std::string>(Parse({}, {{"GRASP_LOG_LEVEL", "loud"}})).find("GRASP_LOG_LEVEL"),
            std::string::npos);
  EXPECT_TRUE(std::holds_alternative<std::string>(Parse({"--max-batch"})));
  EXPECT_TRUE(std::holds_alternative<HelpRequested>(Parse({"--help"})));
  EXPECT_EQ(std::get<ServerConfig>(Parse({"--max-in-flight", "50000"})).max_in_flight, 50000);
  const std::string too_small =
      std::get<std::string>(Parse({"--max-batch", "500", "--max-in-flight", "100"}));
  EXPECT_NE(too_small.find("--max-in-flight (100) must be at least --max-batch (500)"),
            std::string::npos)
      << too_small;
  EXPECT_NE(ServerUsage().find("GRASP_MAX_BATCH"), std::string::npos);
}

// The environment is injected, not read by CLI11's envname() through getenv: so these tests see
// exactly the variables they set, whatever the environment the suite runs in.
TEST(ServerConfig, EnvironmentValuesGoThroughTheFlagsValidators) {
  const std::string threads = std::get<std::string>(Parse({}, {{"GRASP_THREADS", "2000"}}));
  EXPECT_NE(threads.find("GRASP_THREADS"), std::string::npos) << threads;
  EXPECT_NE(threads.find("--threads"), std::string::npos) << threads;
  EXPECT_NE(threads.find("0 to 1024"), std::string::npos) << threads;
  const auto c = std::get<ServerConfig>(Parse({}, {{"GRASP_METRICS_ADDRESS", ""},
                                                   {"GRASP_LOG_FORMAT", "json"},
                                                   {"GRASP_GRACE_PERIOD_S", "2.5"},
                                                   {"GRASP_REFLECTION", "0"},
                                                   {"GRASP_AUTH_TOKEN", "secret"},
                                                   {"GRASP_PORT_FILE", "-port"}}));
  EXPECT_EQ(c.metrics_address, "");  // empty disables the metrics endpoint
  EXPECT_EQ(c.log_format, LogFormat::kJson);
  EXPECT_EQ(c.grace_period_s, 2.5);
  EXPECT_FALSE(c.reflection);
  EXPECT_EQ(c.auth_token, "secret");
  EXPECT_EQ(c.port_file, "-port");  // a value, not a flag
  EXPECT_TRUE(std::holds_alternative<std::string>(Parse({}, {{"GRASP_ADDRESS", ""}})));
}

TEST(ServerConfig, BothFlagSpellingsAndTheLastOfARepeatedFlag) {
  const auto c = std::get<ServerConfig>(
      Parse({"--threads=2", "--grace-period", "1.5", "--metrics-address", "", "--threads", "5"}));
  EXPECT_EQ(c.threads, 5);
  EXPECT_EQ(c.grace_period_s, 1.5);
  EXPECT_EQ(c.metrics_address, "");
}

TEST(ServerConfig, AnUnknownFlagIsNotAMissingValue) {
  // Before CLI11, a last unknown flag was reported as "--verbose needs a value".
  const std::string error = std::get<std::string>(Parse({"--verbose"}));
  EXPECT_NE(error.find("not expected: --verbose"), std::string::npos) << error;
  EXPECT_EQ(error.find("needs a value"), std::string::npos) << error;
  const std::string positional = std::get<std::string>(Parse({"serve"}));
  EXPECT_NE(positional.find("not expected: serve"), std::string::npos) << positional;
}

TEST(ServerConfig, BadValuesNameTheFlagAndWhatItAccepts) {
  auto error = [](std::vector<std::string> args) {
    return std::get<std::string>(Parse(std::move(args)));
  };
  EXPECT_NE(error({"--max-batch=0"}).find("--max-batch: Value 0 not in range 1 to 500000"),
            std::string::npos)
      << error({"--max-batch=0"});
  EXPECT_NE(error({"--log-level", "loud"}).find("--log-level"), std::string::npos);
  EXPECT_NE(error({"--log-level", "loud"}).find("critical"), std::string::npos)
      << error({"--log-level", "loud"});
  EXPECT_NE(error({"--log-format", "xml"}).find("--log-format"), std::string::npos);
  EXPECT_NE(error({"--address", "50051"}).find("--address: expected host:port"), std::string::npos)
      << error({"--address", "50051"});
  EXPECT_NE(error({"--metrics-address", "9464"}).find("host:port or empty"), std::string::npos);
  EXPECT_NE(error({"--reflection", "yes"}).find("--reflection"), std::string::npos);
  // NaN passes every comparison, so a plain range check would let it through.
  EXPECT_NE(error({"--grace-period", "nan"}).find("--grace-period: expected seconds in 0..3600"),
            std::string::npos)
      << error({"--grace-period", "nan"});
  EXPECT_NE(error({"--shutdown-delay", "-1"}).find("--shutdown-delay"), std::string::npos);
  EXPECT_NE(error({"--max-in-flight", "100000001"}).find("--max-in-flight"), std::string::npos);
  EXPECT_NE(error({"--threads", "1.5"}).find("--threads"), std::string::npos);
  // A port beyond 65535 would be wrapped by gRPC to another one; a name is not a port.
  for (const char* address :
       {"127.0.0.1:99999", "127.0.0.1:65536", "127.0.0.1:", "127.0.0.1:http", "[::]:-1"}) {
    EXPECT_NE(error({"--address", address}).find("with a port in 0..65535"), std::string::npos)
        << address << ": " << error({"--address", address});
  }
  EXPECT_NE(error({"--metrics-address", "0.0.0.0:70000"}).find("--metrics-address"),
            std::string::npos);
  for (const char* address :
       {"127.0.0.1:0", "0.0.0.0:65535", "[::]:50051", "localhost:1", "unix:/tmp/grasp.sock"}) {
    EXPECT_TRUE(std::holds_alternative<ServerConfig>(Parse({"--address", address}))) << address;
  }
  // GRASP_AUTH_TOKEN set but empty is a secret that did not arrive, not "no authentication".
  EXPECT_NE(std::get<std::string>(Parse({}, {{"GRASP_AUTH_TOKEN", ""}}))
                .find("GRASP_AUTH_TOKEN is set but empty"),
            std::string::npos);
  EXPECT_EQ(std::get<ServerConfig>(Parse({}, {{"GRASP_AUTH_TOKEN", "s3cret"}})).auth_token,
            "s3cret");
  // ... unless a token file gives the token.
  EXPECT_TRUE(std::holds_alternative<ServerConfig>(
      Parse({"--auth-token-file", "/run/token"}, {{"GRASP_AUTH_TOKEN", ""}})));
}

TEST(ServerConfig, CrossFlagRules) {
  EXPECT_TRUE(std::holds_alternative<ServerConfig>(
      Parse({"--max-batch", "500", "--max-in-flight", "500"})));
  EXPECT_NE(std::get<std::string>(Parse({"--tls-cert", "c.pem"})).find("go together"),
            std::string::npos);
  EXPECT_NE(std::get<std::string>(Parse({}, {{"GRASP_TLS_KEY", "k.pem"}})).find("go together"),
            std::string::npos);
  EXPECT_NE(std::get<std::string>(Parse({"--tls-client-ca", "ca.pem"})).find("mutual TLS is TLS"),
            std::string::npos);
  const auto tls = std::get<ServerConfig>(
      Parse({"--tls-cert", "c.pem", "--tls-key=k.pem"}, {{"GRASP_TLS_CLIENT_CA", "ca.pem"}}));
  EXPECT_EQ(tls.tls_client_ca_file, "ca.pem");
  EXPECT_EQ(tls.tls_key_file, "k.pem");
}

TEST(ServerConfig, UsageListsEveryFlagWithItsVariableAndTheActualDefault) {
  const std::string usage = ServerUsage();
  for (const char* line :
       {"  --address (GRASP_ADDRESS)\n", "  --tls-client-ca (GRASP_TLS_CLIENT_CA)\n",
        "  --auth-token-file (GRASP_AUTH_TOKEN_FILE)\n", "  --evaluate (GRASP_EVALUATE)\n"}) {
    EXPECT_NE(usage.find(line), std::string::npos) << line << usage;
  }
  const ServerConfig defaults;
  EXPECT_NE(usage.find("(default " + defaults.address + ")"), std::string::npos) << usage;
  EXPECT_NE(usage.find("(default " + std::to_string(defaults.max_in_flight) + ")"),
            std::string::npos)
      << usage;
  EXPECT_NE(usage.find("(default text)"), std::string::npos) << usage;
  EXPECT_NE(usage.find("(default true)"), std::string::npos) << usage;
}

}  // namespace
}  // namespace grasp::server

#include "client/cpp/command_line.h"
#include "client/cpp/model_names.h"

#include <algorithm>
#include <map>

#include <google/protobuf/descriptor.h>

#include <gtest/gtest.h>

namespace grasp::client {
namespace {

ParsedCommandLine Parse(std::vector<std::string> args, std::map<std::string, std::string> env = {}) {
  return ParseCommandLine(args, [&](const std::string& name) -> std::optional<std::string> {
    const auto it = env.find(name);
    if (it == env.end()) return std::nullopt;
    return it->second;
  });
}

std::string Error(std::vector<std::string> args) {
  const auto parsed = Parse(std::move(args));
  return std::holds_alternative<std::string>(parsed) ? std::get<std::string>(parsed) : "(no error)";
}

TEST(ClientCommandLine, ConnectionFlagsGoBeforeOrAfterTheCommand) {
  const auto before = std::get<CommandLine>(
      Parse({"--address", "10.0.0.1:1", "--json", "--deadline=2.5", "evaluate", "b.json", "--per-condition"}));
  EXPECT_EQ(before.command, "evaluate");
  EXPECT_EQ(before.file, "b.json");
  EXPECT_EQ(before.options.address, "10.0.0.1:1");
  EXPECT_EQ(before.options.deadline, std::chrono::milliseconds(2500));
  EXPECT_TRUE(before.json);
  EXPECT_TRUE(before.per_condition);
  const auto after = std::get<CommandLine>(
      Parse({"health", "--address=10.0.0.2:2", "--retries", "1", "--service", "grasp.v1.GraspService"}));
  EXPECT_EQ(after.command, "health");
  EXPECT_EQ(after.options.address, "10.0.0.2:2");
  EXPECT_EQ(after.options.max_attempts, 1);
  EXPECT_EQ(after.service, "grasp.v1.GraspService");
  EXPECT_FALSE(after.options.tls.enabled);
}

TEST(ClientCommandLine, TheAddressFlagWinsOverTheEnvironment) {
  EXPECT_EQ(std::get<CommandLine>(Parse({"health"}, {{"GRASP_ADDRESS", "env:1"}})).options.address, "env:1");
  EXPECT_EQ(std::get<CommandLine>(Parse({"health", "--address", "flag:2"}, {{"GRASP_ADDRESS", "env:1"}}))
                .options.address,
            "flag:2");
  EXPECT_EQ(std::get<CommandLine>(Parse({"health"}, {{"GRASP_ADDRESS", ""}})).options.address,
            ClientOptions().address);  // empty means unset
}

TEST(ClientCommandLine, PredictCollectsContactsAndTypedValues) {
  const auto c = std::get<CommandLine>(Parse({"predict", "--contact", "0,-0.035,0,0,1,0,1", "--contact=1,2,3",
                                              "--contact", "4,5,6", "--weights", "kh", "--grip-force", "5",
                                              "--grip-forces", "1,5.5,10", "--model", "tradeoff", "req.json"}));
  EXPECT_EQ(c.command, "predict");
  ASSERT_EQ(c.contacts.size(), 3u);
  EXPECT_EQ(c.contacts[1], "1,2,3");
  EXPECT_EQ(c.file, "req.json");  // not taken as a fourth contact
  EXPECT_EQ(c.weights, "kh");
  EXPECT_EQ(c.grip_force_n, 5.0);
  ASSERT_TRUE(c.grip_forces_n.has_value());
  EXPECT_EQ(*c.grip_forces_n, (std::vector<double>{1.0, 5.5, 10.0}));
  EXPECT_EQ(c.model, "tradeoff");  // an alias kept by model_names.h
  EXPECT_FALSE(c.weight_n.has_value());
  EXPECT_FALSE(c.margin_rad.has_value());
  EXPECT_EQ(std::get<CommandLine>(Parse({"predict", "-"})).file, "-");  // stdin
}

TEST(ClientCommandLine, FitAndLoadFlags) {
  const auto fit = std::get<CommandLine>(Parse({"fit", "b.json", "--free", "4,5,6,7", "--evaluations", "40"}));
  EXPECT_EQ(fit.free_joints, (std::vector<int>{4, 5, 6, 7}));
  EXPECT_EQ(fit.max_evaluations_per_start, 40);
  const auto load = std::get<CommandLine>(Parse({"--json", "load", "--rpc", "check", "--count", "40"}));
  EXPECT_EQ(load.rpc, "check");
  EXPECT_EQ(load.count, 40);
  EXPECT_EQ(load.concurrency, 4);
  EXPECT_EQ(load.batch, "data/example-batch.json");
  const auto tls = std::get<CommandLine>(Parse({"--ca", "ca.pem", "health"}));
  EXPECT_TRUE(tls.options.tls.enabled);  // --ca alone means TLS
  EXPECT_EQ(tls.options.tls.ca_file, "ca.pem");
}

TEST(ClientCommandLine, UsageErrorsNameTheFlagAndWhatItAccepts) {
  EXPECT_NE(Error({"--retries", "0", "health"}).find("--retries"), std::string::npos);
  EXPECT_NE(Error({"load", "--rpc", "stream"}).find("--rpc: stream not in {predict,check,evaluate}"),
            std::string::npos)
      << Error({"load", "--rpc", "stream"});
  EXPECT_NE(Error({"predict", "--weights", "kx"}).find("--weights"), std::string::npos);
  EXPECT_NE(Error({"predict", "--grip-force", "five"}).find("--grip-force"), std::string::npos);
  EXPECT_NE(Error({"fit", "b.json", "--free", "4,x"}).find("--free"), std::string::npos);
  EXPECT_NE(Error({"fit", "b.json", "--evaluations", "0"}).find("--evaluations"), std::string::npos);
  EXPECT_NE(Error({"load", "--duration", "-1"}).find("--duration"), std::string::npos);
  EXPECT_NE(Error({"evaluate"}).find("FILE is required"), std::string::npos) << Error({"evaluate"});
}

TEST(ClientCommandLine, UnknownFlagsAndCommandsAreNotMissingValues) {
  // Before CLI11, a last unknown flag was reported as "--verbose needs a value".
  EXPECT_NE(Error({"health", "--verbose"}).find("not expected: --verbose"), std::string::npos)
      << Error({"health", "--verbose"});
  EXPECT_NE(Error({"bogus"}).find("not expected: bogus"), std::string::npos) << Error({"bogus"});
  // A command's own flag belongs after the command.
  EXPECT_NE(Error({"health", "--per-condition"}).find("not expected"), std::string::npos);
  EXPECT_NE(Error({"evaluate", "a.json", "b.json"}).find("not expected: b.json"), std::string::npos);
  EXPECT_TRUE(std::get<CommandLine>(Parse({})).command.empty());  // main reports "no command"
}

TEST(ClientCommandLine, HelpListsTheCommandsOrOneCommandsFlags) {
  const std::string top = std::get<CommandLineHelp>(Parse({"--help"})).text;
  for (const char* word : {"predict", "evaluate", "fit", "health", "load", "--address", "GRASP_ADDRESS",
                           "GRASP_TOKEN", "exit codes"}) {
    EXPECT_NE(top.find(word), std::string::npos) << word << "\n" << top;
  }
  const std::string predict = std::get<CommandLineHelp>(Parse({"predict", "--help"})).text;
  EXPECT_NE(predict.find("--contact"), std::string::npos) << predict;
  EXPECT_NE(predict.find("--grip-forces"), std::string::npos) << predict;
  EXPECT_EQ(predict.find("--per-condition"), std::string::npos) << predict;
}

// The model names come from the proto enum: every wire model has one, it parses back, and the
// short alias of an earlier release still works. The parser refuses other names, listing them.
TEST(ClientCommandLine, ModelNamesComeFromTheProtoEnum) {
  const std::vector<std::string> names = CommandLineModelNames();
  const google::protobuf::EnumDescriptor* descriptor = grasp::v1::Model_descriptor();
  int models = 0;
  for (int i = 0; i < descriptor->value_count(); ++i) {
    const auto wire = static_cast<grasp::v1::Model>(descriptor->value(i)->number());
    if (wire == grasp::v1::MODEL_UNSPECIFIED) continue;
    ++models;
    const std::string name = CommandLineModelName(wire);
    EXPECT_EQ(ParseCommandLineModel(name), wire) << name;
    EXPECT_NE(std::find(names.begin(), names.end(), name), names.end()) << name;
  }
  EXPECT_EQ(CommandLineModelName(grasp::v1::MODEL_STABLE_MIN_TORQUE), "stable-min-torque");
  EXPECT_EQ(CommandLineModelName(grasp::v1::MODEL_MIN_TORQUE), "min-torque");
  EXPECT_EQ(ParseCommandLineModel("tradeoff"), grasp::v1::MODEL_TORQUE_STABILITY_TRADEOFF);
  EXPECT_EQ(ParseCommandLineModel("torque-stability-tradeoff"), grasp::v1::MODEL_TORQUE_STABILITY_TRADEOFF);
  EXPECT_EQ(ParseCommandLineModel("stable"), std::nullopt);
  EXPECT_EQ(static_cast<int>(names.size()), models + 1);  // + the alias
  const std::string error = Error({"predict", "--model", "stable", "req.json"});
  EXPECT_NE(error.find("--model"), std::string::npos) << error;
  EXPECT_NE(error.find("virtual-finger"), std::string::npos) << error;
}

}  // namespace
}  // namespace grasp::client

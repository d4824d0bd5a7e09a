#include "client/cpp/model_names.h"

#include <algorithm>
#include <cctype>
#include <utility>

#include <google/protobuf/descriptor.h>

namespace grasp::client {

namespace {

// Short names an earlier client accepted; each stays an alias of its model.
constexpr std::pair<std::string_view, grasp::v1::Model> kAliases[] = {
    {"tradeoff", grasp::v1::MODEL_TORQUE_STABILITY_TRADEOFF},
};

// Every model of the enum but MODEL_UNSPECIFIED, in enum order.
std::vector<grasp::v1::Model> WireModels() {
  std::vector<grasp::v1::Model> models;
  const google::protobuf::EnumDescriptor* descriptor = grasp::v1::Model_descriptor();
  for (int i = 0; i < descriptor->value_count(); ++i) {
    const auto model = static_cast<grasp::v1::Model>(descriptor->value(i)->number());
    if (model != grasp::v1::MODEL_UNSPECIFIED) models.push_back(model);
  }
  return models;
}

}  // namespace

std::string CommandLineModelName(grasp::v1::Model model) {
  constexpr std::string_view kPrefix = "MODEL_";
  std::string name = grasp::v1::Model_Name(model);
  if (name.starts_with(kPrefix)) name.erase(0, kPrefix.size());
  std::transform(name.begin(), name.end(), name.begin(),
                 [](unsigned char c) { return c == '_' ? '-' : static_cast<char>(std::tolower(c)); });
  return name;
}

std::vector<std::string> CommandLineModelNames() {
  std::vector<std::string> names;
  for (grasp::v1::Model model : WireModels()) names.push_back(CommandLineModelName(model));
  for (const auto& [alias, model] : kAliases) names.emplace_back(alias);
  return names;
}

std::optional<grasp::v1::Model> ParseCommandLineModel(std::string_view name) {
  for (grasp::v1::Model model : WireModels()) {
    if (CommandLineModelName(model) == name) return model;
  }
  for (const auto& [alias, model] : kAliases) {
    if (alias == name) return model;
  }
  return std::nullopt;
}

}  // namespace grasp::client

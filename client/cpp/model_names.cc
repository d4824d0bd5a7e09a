#include "client/cpp/model_names.h"

#include <utility>

#include "client/cpp/enum_names.h"

namespace grasp::client {

namespace {

// Short names an earlier client accepted; each stays an alias of its model.
constexpr std::pair<std::string_view, grasp::v1::Model> kAliases[] = {
    {"tradeoff", grasp::v1::MODEL_TORQUE_STABILITY_TRADEOFF},
};

}  // namespace

std::string CommandLineModelName(grasp::v1::Model model) { return CommandLineName(model); }

std::vector<std::string> CommandLineModelNames() {
  std::vector<std::string> names = CommandLineNames<grasp::v1::Model>();
  for (const auto& [alias, model] : kAliases) names.emplace_back(alias);
  return names;
}

std::optional<grasp::v1::Model> ParseCommandLineModel(std::string_view name) {
  if (const auto model = ParseCommandLineName<grasp::v1::Model>(name)) return model;
  for (const auto& [alias, model] : kAliases) {
    if (alias == name) return model;
  }
  return std::nullopt;
}

}  // namespace grasp::client

#pragma once
/// @file
/// The command line's names of the models, derived from the proto enum grasp.v1.Model
/// (enum_names.h): a model added to the proto is named here with no edit ("MODEL_STABLE_MIN_TORQUE"
/// -> "stable-min-torque").

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "grasp/v1/types.pb.h"

namespace grasp::client {

/// The command-line name of a wire model: its enum name without "MODEL_", lower case, '_' -> '-'.
std::string CommandLineModelName(grasp::v1::Model model);

/// Every name --model accepts, in enum order: each model's name, then the short aliases kept from
/// earlier releases ("tradeoff").
std::vector<std::string> CommandLineModelNames();

/// The wire model a command-line name stands for, or nullopt.
std::optional<grasp::v1::Model> ParseCommandLineModel(std::string_view name);

}  // namespace grasp::client

#pragma once
/// @file
/// The names a person types for the values of a grasp.v1 enum (grasp-client's flags), derived from
/// the proto: the value's name without the enum's prefix (what its zero value's name has before
/// "UNSPECIFIED"), lower case, '_' -> '-': WEIGHT_PRESET_KH -> "kh", MODEL_MIN_TORQUE ->
/// "min-torque". A value added to the proto is named here with no edit. The Python client applies
/// the same rule (client/python/grasp_client/enum_names.py: its command line and CSV import).

#include <google/protobuf/descriptor.h>
#include <google/protobuf/generated_enum_reflection.h>

#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace grasp::client {

/// The name of one enum value.
std::string CommandLineEnumName(const google::protobuf::EnumValueDescriptor& value);

/// Every value's name but the zero (UNSPECIFIED) value's, in enum order.
std::vector<std::string> CommandLineEnumNames(const google::protobuf::EnumDescriptor& descriptor);

/// The number of the value (not the zero one) that `name` names, or nullopt.
std::optional<int> ParseCommandLineEnum(const google::protobuf::EnumDescriptor& descriptor,
                                        std::string_view name);

/// The same for a generated enum type, e.g. CommandLineNames<grasp::v1::WeightPreset>() = {"kb",
/// "kh"}.
template <typename Enum>
std::string CommandLineName(Enum value) {
  const google::protobuf::EnumValueDescriptor* v =
      google::protobuf::GetEnumDescriptor<Enum>()->FindValueByNumber(static_cast<int>(value));
  return v == nullptr ? std::to_string(static_cast<int>(value)) : CommandLineEnumName(*v);
}

template <typename Enum>
std::vector<std::string> CommandLineNames() {
  return CommandLineEnumNames(*google::protobuf::GetEnumDescriptor<Enum>());
}

template <typename Enum>
std::optional<Enum> ParseCommandLineName(std::string_view name) {
  const std::optional<int> number =
      ParseCommandLineEnum(*google::protobuf::GetEnumDescriptor<Enum>(), name);
  if (!number) return std::nullopt;
  return static_cast<Enum>(*number);
}

}  // namespace grasp::client

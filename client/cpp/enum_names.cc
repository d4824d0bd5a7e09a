#include "client/cpp/enum_names.h"

#include <cctype>

namespace grasp::client {

namespace {

// The enum's prefix: its zero value's name up to "UNSPECIFIED" ("WEIGHT_PRESET_"), or "" when
// the zero value does not follow that convention.
std::string_view Prefix(const google::protobuf::EnumDescriptor& descriptor) {
  constexpr std::string_view kUnspecified = "UNSPECIFIED";
  const google::protobuf::EnumValueDescriptor* zero = descriptor.FindValueByNumber(0);
  if (zero == nullptr) return {};
  const std::string_view name = zero->name();
  if (!name.ends_with(kUnspecified)) return {};
  return name.substr(0, name.size() - kUnspecified.size());
}

}  // namespace

std::string CommandLineEnumName(const google::protobuf::EnumValueDescriptor& value) {
  std::string_view name = value.name();
  const std::string_view prefix = Prefix(*value.type());
  if (name.starts_with(prefix)) name.remove_prefix(prefix.size());
  std::string typed;
  for (const unsigned char c : name) typed += c == '_' ? '-' : static_cast<char>(std::tolower(c));
  return typed;
}

std::vector<std::string> CommandLineEnumNames(const google::protobuf::EnumDescriptor& descriptor) {
  std::vector<std::string> names;
  for (int i = 0; i < descriptor.value_count(); ++i) {
    if (descriptor.value(i)->number() != 0)
      names.push_back(CommandLineEnumName(*descriptor.value(i)));
  }
  return names;
}

std::optional<int> ParseCommandLineEnum(const google::protobuf::EnumDescriptor& descriptor,
                                        std::string_view name) {
  for (int i = 0; i < descriptor.value_count(); ++i) {
    const google::protobuf::EnumValueDescriptor& value = *descriptor.value(i);
    if (value.number() != 0 && CommandLineEnumName(value) == name) return value.number();
  }
  return std::nullopt;
}

}  // namespace grasp::client

#pragma once
/// @file
/// A broken input rule, named by the path of the field that broke it.

#include <string>
#include <vector>

namespace grasp::server {

struct FieldViolation {
  /// Path of the field, for example "conditions[3].condition.contacts[1].normal".
  std::string field;
  /// The rule, with the offending value.
  std::string description;
};

using FieldViolations = std::vector<FieldViolation>;

/// "a.b" from "a" and "b"; either may be empty.
std::string JoinFieldPath(const std::string& prefix, const std::string& field);

}  // namespace grasp::server

#pragma once
/// @file
/// The one exception type the core throws for input it cannot accept. It names the offending field
/// with a path relative to the call (for example "contacts[1].normal"), so that a caller can prefix
/// its own location and report a full path.

#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>

namespace grasp {

class GraspError : public std::invalid_argument {
 public:
  /// @param field path of the offending input, relative to the call; may be empty.
  /// @param rule what the input broke, with the offending values.
  GraspError(std::string field, std::string rule)
      : std::invalid_argument(field.empty() ? rule : field + ": " + rule),
        field_(std::move(field)),
        rule_(std::move(rule)) {}

  const std::string& field() const { return field_; }
  const std::string& rule() const { return rule_; }

 private:
  std::string field_;
  std::string rule_;
};

/// Concatenates its arguments with operator<< (the offending values in a message).
template <typename... Args>
std::string Describe(Args&&... args) {
  std::ostringstream out;
  out.precision(12);
  (out << ... << std::forward<Args>(args));
  return out.str();
}

}  // namespace grasp

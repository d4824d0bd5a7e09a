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

/// A GraspError located in one item of a list the call takes (a condition of an experiment, a
/// sample of a fit): the item's index and the path inside the item stay separate, so that a caller
/// maps them to its own names without editing strings. `field()` is the full path relative to the
/// call, for example "samples[3].condition.contacts[0]".
class IndexedGraspError : public GraspError {
 public:
  /// @param list the call's name of the list ("conditions", "samples").
  /// @param index the item's index in it, >= 0.
  /// @param item_field path inside the item; empty for the whole item.
  /// @param rule what the input broke, with the offending values.
  IndexedGraspError(const std::string& list, int index, std::string item_field, std::string rule)
      : GraspError(list + "[" + std::to_string(index) + "]" + (item_field.empty() ? "" : "." + item_field),
                   std::move(rule)),
        index_(index),
        item_field_(std::move(item_field)) {}

  int index() const { return index_; }
  const std::string& item_field() const { return item_field_; }

 private:
  int index_;
  std::string item_field_;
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

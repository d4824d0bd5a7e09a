#pragma once
/// @file
/// The one exception type the core throws for input it cannot accept. It names each offending
/// field with a path relative to the call (for example "contacts[1].normal"), so that a caller can
/// prefix its own location and report a full path. A validator collects every rule the input
/// breaks (RuleViolations) and throws them together, so that a caller can report all of them at
/// once instead of one per attempt.

#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace grasp::core {

/// One broken input rule.
struct RuleViolation {
  /// Path of the offending input, relative to the call; may be empty.
  std::string field;
  /// What the input broke, with the offending values.
  std::string rule;
};

/// Every rule an input breaks, in the order checked.
using RuleViolations = std::vector<RuleViolation>;

class GraspError : public std::invalid_argument {
 public:
  /// @param field path of the offending input, relative to the call; may be empty.
  /// @param rule what the input broke, with the offending values.
  GraspError(std::string field, std::string rule)
      : GraspError(RuleViolations{{std::move(field), std::move(rule)}}) {}

  /// @param violations at least one.
  explicit GraspError(RuleViolations violations)
      : std::invalid_argument(Summary(violations)), violations_(std::move(violations)) {
    if (violations_.empty()) violations_.push_back({"", "invalid input"});
  }

  /// The first violation's field and rule.
  const std::string& field() const { return violations_.front().field; }
  const std::string& rule() const { return violations_.front().rule; }
  /// Every violation (at least one).
  const RuleViolations& violations() const { return violations_; }

 private:
  static std::string Summary(const RuleViolations& violations) {
    std::string out;
    for (const RuleViolation& v : violations) {
      if (!out.empty()) out += "; ";
      out += v.field.empty() ? v.rule : v.field + ": " + v.rule;
    }
    return out.empty() ? "invalid input" : out;
  }

  RuleViolations violations_;
};

/// @throws GraspError holding every violation, when there is at least one.
inline void ThrowIfAny(RuleViolations violations) {
  if (!violations.empty()) throw GraspError(std::move(violations));
}

/// Runs `validator` (a callable that may throw GraspError) and appends every violation it throws
/// to `out`, with `prefix` joined before each field. Returns whether it passed.
template <typename Validator>
bool CollectViolations(RuleViolations* out, const std::string& prefix, Validator&& validator) {
  try {
    validator();
    return true;
  } catch (const GraspError& e) {
    for (const RuleViolation& v : e.violations()) {
      out->push_back({prefix.empty()    ? v.field
                      : v.field.empty() ? prefix
                                        : prefix + "." + v.field,
                      v.rule});
    }
    return false;
  }
}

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
      : GraspError(
            list + "[" + std::to_string(index) + "]" + (item_field.empty() ? "" : "." + item_field),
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

}  // namespace grasp::core

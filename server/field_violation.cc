#include "server/field_violation.h"

namespace grasp::server {

std::string JoinFieldPath(const std::string& prefix, const std::string& field) {
  if (prefix.empty()) return field;
  if (field.empty()) return prefix;
  return prefix + "." + field;
}

std::string SummariseViolations(const FieldViolations& violations) {
  std::string out;
  for (const FieldViolation& v : violations) {
    if (!out.empty()) out += "; ";
    out += v.field.empty() ? v.description : v.field + ": " + v.description;
  }
  return out;
}

}  // namespace grasp::server

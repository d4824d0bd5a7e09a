#include "server/field_violation.h"

namespace grasp::server {

std::string JoinFieldPath(const std::string& prefix, const std::string& field) {
  if (prefix.empty()) return field;
  if (field.empty()) return prefix;
  return prefix + "." + field;
}

}  // namespace grasp::server

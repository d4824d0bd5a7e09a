#include "server/error_status.h"

#include <string>

namespace grasp::server {

grpc::Status InvalidArgumentStatus(const FieldViolations& violations) {
  constexpr size_t kShown = 10;
  std::string message;
  for (size_t i = 0; i < violations.size() && i < kShown; ++i) {
    if (!message.empty()) message += "; ";
    message += violations[i].field.empty() ? violations[i].description
                                           : violations[i].field + ": " + violations[i].description;
  }
  if (violations.size() > kShown) {
    message += "; and " + std::to_string(violations.size() - kShown) + " more (see details)";
  }
  v1::BadRequest bad_request;
  for (const FieldViolation& v : violations) {
    v1::FieldViolation* out = bad_request.add_field_violations();
    out->set_field(v.field);
    out->set_description(v.description);
  }
  v1::RpcStatus details;
  details.set_code(grpc::StatusCode::INVALID_ARGUMENT);
  details.set_message(message);
  details.add_details()->PackFrom(bad_request);
  return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, message, details.SerializeAsString());
}

v1::BadRequest BadRequestOf(const grpc::Status& status) {
  v1::BadRequest bad_request;
  v1::RpcStatus details;
  if (!details.ParseFromString(status.error_details())) return bad_request;
  for (const auto& any : details.details()) {
    if (any.UnpackTo(&bad_request)) break;
  }
  return bad_request;
}

}  // namespace grasp::server

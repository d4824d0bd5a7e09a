#include "server/error_status.h"

#include <algorithm>
#include <string>

namespace grasp::server {
namespace {

// At most `bytes` of `text`, cut before a UTF-8 continuation byte, with "..." when cut.
std::string Truncated(const std::string& text, size_t bytes) {
  if (text.size() <= bytes) return text;
  size_t end = bytes > 3 ? bytes - 3 : 0;
  while (end > 0 && (static_cast<unsigned char>(text[end]) & 0xC0) == 0x80) --end;
  return text.substr(0, end) + "...";
}

std::string Line(const FieldViolation& v) {
  return v.field.empty() ? v.description : v.field + ": " + v.description;
}

}  // namespace

grpc::Status InvalidArgumentStatus(const FieldViolations& violations) {
  // The message names the first few violations; the details list up to kMaxDetailedViolations,
  // each cut to kMaxViolationBytes, then one entry counting the rest.
  constexpr size_t kShown = 5;
  std::string message;
  for (size_t i = 0; i < violations.size() && i < kShown; ++i) {
    if (!message.empty()) message += "; ";
    message += Truncated(Line(violations[i]), kMaxViolationBytes);
  }
  if (violations.size() > kShown) {
    message += "; and " + std::to_string(violations.size() - kShown) + " more (see details)";
  }
  message = Truncated(message, kMaxStatusMessageBytes);

  v1::RpcStatus details;
  details.set_code(grpc::StatusCode::INVALID_ARGUMENT);
  details.set_message(message);
  size_t detailed = std::min(violations.size(), kMaxDetailedViolations);
  while (true) {
    v1::BadRequest bad_request;
    for (size_t i = 0; i < detailed; ++i) {
      v1::FieldViolation* out = bad_request.add_field_violations();
      out->set_field(Truncated(violations[i].field, kMaxViolationBytes / 2));
      out->set_description(Truncated(violations[i].description, kMaxViolationBytes));
    }
    if (detailed < violations.size()) {
      bad_request.add_field_violations()->set_description("and " + std::to_string(violations.size() - detailed) +
                                                          " more violations, not listed");
    }
    details.clear_details();
    details.add_details()->PackFrom(bad_request);
    // Message and details travel in metadata: the whole status stays within kMaxStatusBytes.
    if (detailed == 0 || message.size() + details.ByteSizeLong() <= kMaxStatusBytes) break;
    --detailed;
  }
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

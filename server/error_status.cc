#include "server/error_status.h"

#include <algorithm>
#include <string>
#include <string_view>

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

// google.rpc's type URL of the wire-compatible message `name` (e.g. "ErrorInfo").
std::string TypeUrl(std::string_view name) {
  return "type.googleapis.com/google.rpc." + std::string(name);
}

void PackAs(const google::protobuf::Message& message, std::string_view name,
            v1::RpcStatus* status) {
  google::protobuf::Any* any = status->add_details();
  any->set_type_url(TypeUrl(name));
  any->set_value(message.SerializeAsString());
}

// Unpacks the detail named `name` (google.rpc's type URL, or grasp.v1's from older servers).
template <typename Message>
std::optional<Message> DetailOf(const grpc::Status& status, std::string_view name) {
  v1::RpcStatus details;
  if (status.error_details().empty() || !details.ParseFromString(status.error_details()))
    return std::nullopt;
  const std::string grasp_url = "type.googleapis.com/grasp.v1." + std::string(name);
  for (const google::protobuf::Any& any : details.details()) {
    if (any.type_url() != TypeUrl(name) && any.type_url() != grasp_url) continue;
    Message message;
    if (message.ParseFromString(any.value())) return message;
  }
  return std::nullopt;
}

v1::ErrorInfo MakeErrorInfo(std::string_view reason,
                            const std::map<std::string, std::string>& metadata) {
  v1::ErrorInfo info;
  info.set_reason(std::string(reason));
  info.set_domain(std::string(kErrorDomain));
  for (const auto& [key, value] : metadata) (*info.mutable_metadata())[key] = value;
  return info;
}

}  // namespace

grpc::Status ErrorStatus(grpc::StatusCode code, std::string message, std::string_view reason,
                         const std::map<std::string, std::string>& metadata,
                         std::optional<std::chrono::milliseconds> retry_delay) {
  message = Truncated(message, kMaxStatusMessageBytes);
  v1::RpcStatus details;
  details.set_code(code);
  details.set_message(message);
  PackAs(MakeErrorInfo(reason, metadata), "ErrorInfo", &details);
  if (retry_delay) {
    v1::RetryInfo retry;
    retry.mutable_retry_delay()->set_seconds(retry_delay->count() / 1000);
    retry.mutable_retry_delay()->set_nanos(
        static_cast<int32_t>(retry_delay->count() % 1000 * 1000000));
    PackAs(retry, "RetryInfo", &details);
  }
  return grpc::Status(code, message, details.SerializeAsString());
}

std::optional<v1::ErrorInfo> ErrorInfoOf(const grpc::Status& status) {
  return DetailOf<v1::ErrorInfo>(status, "ErrorInfo");
}

std::optional<std::chrono::milliseconds> RetryDelayOf(const grpc::Status& status) {
  const std::optional<v1::RetryInfo> retry = DetailOf<v1::RetryInfo>(status, "RetryInfo");
  if (!retry) return std::nullopt;
  return std::chrono::milliseconds(retry->retry_delay().seconds() * 1000 +
                                   retry->retry_delay().nanos() / 1000000);
}

std::string ViolationsMessage(const FieldViolations& violations) {
  constexpr size_t kShown = 5;
  std::string message;
  for (size_t i = 0; i < violations.size() && i < kShown; ++i) {
    if (!message.empty()) message += "; ";
    message += Truncated(Line(violations[i]), kMaxViolationBytes);
  }
  if (violations.size() > kShown) {
    message += "; and " + std::to_string(violations.size() - kShown) + " more (see details)";
  }
  return Truncated(message, kMaxStatusMessageBytes);
}

FieldViolations ListedViolations(const FieldViolations& violations, size_t max_listed) {
  const size_t listed = std::min(violations.size(), max_listed);
  FieldViolations out;
  out.reserve(listed + 1);
  for (size_t i = 0; i < listed; ++i) {
    out.push_back({Truncated(violations[i].field, kMaxViolationBytes / 2),
                   Truncated(violations[i].description, kMaxViolationBytes)});
  }
  if (listed < violations.size()) {
    out.push_back(
        {"", "and " + std::to_string(violations.size() - listed) + " more violations, not listed"});
  }
  return out;
}

grpc::Status InvalidArgumentStatus(const FieldViolations& violations) {
  // The message names the first few violations; the details list up to kMaxDetailedViolations,
  // then one entry counting the rest.
  const std::string message = ViolationsMessage(violations);
  v1::RpcStatus details;
  details.set_code(grpc::StatusCode::INVALID_ARGUMENT);
  details.set_message(message);
  size_t detailed = std::min(violations.size(), kMaxDetailedViolations);
  while (true) {
    v1::BadRequest bad_request;
    for (const FieldViolation& v : ListedViolations(violations, detailed)) {
      v1::FieldViolation* out = bad_request.add_field_violations();
      out->set_field(v.field);
      out->set_description(v.description);
    }
    details.clear_details();
    PackAs(MakeErrorInfo(error_reason::kInvalidFields,
                         {{"violations", std::to_string(violations.size())}}),
           "ErrorInfo", &details);
    PackAs(bad_request, "BadRequest", &details);
    // Message and details travel in metadata: the whole status stays within kMaxStatusBytes.
    if (detailed == 0 || message.size() + details.ByteSizeLong() <= kMaxStatusBytes) break;
    --detailed;
  }
  return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, message, details.SerializeAsString());
}

v1::BadRequest BadRequestOf(const grpc::Status& status) {
  return DetailOf<v1::BadRequest>(status, "BadRequest").value_or(v1::BadRequest{});
}

}  // namespace grasp::server

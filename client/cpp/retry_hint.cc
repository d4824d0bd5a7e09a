#include "client/cpp/retry_hint.h"

#include <charconv>
#include <string_view>

#include "grasp/v1/errors.pb.h"

namespace grasp::client {
namespace {

std::optional<std::chrono::milliseconds> RetryInfoDelay(const grpc::Status& status) {
  v1::RpcStatus details;
  if (status.error_details().empty() || !details.ParseFromString(status.error_details()))
    return std::nullopt;
  for (const google::protobuf::Any& any : details.details()) {
    if (any.type_url() != "type.googleapis.com/google.rpc.RetryInfo") continue;
    v1::RetryInfo retry;
    if (!retry.ParseFromString(any.value())) continue;
    const auto& d = retry.retry_delay();
    if (d.seconds() < 0 || d.nanos() < 0) continue;
    return std::chrono::milliseconds(d.seconds() * 1000 + d.nanos() / 1000000);
  }
  return std::nullopt;
}

std::optional<std::chrono::milliseconds> TrailerDelay(
    const std::multimap<grpc::string_ref, grpc::string_ref>& trailers, std::string_view key) {
  const auto it = trailers.find(grpc::string_ref(key.data(), key.size()));
  if (it == trailers.end()) return std::nullopt;
  long ms = 0;
  const char* begin = it->second.data();
  const char* end = begin + it->second.size();
  const auto [ptr, error] = std::from_chars(begin, end, ms);
  if (error != std::errc() || ptr != end || ms < 0) return std::nullopt;
  return std::chrono::milliseconds(ms);
}

}  // namespace

std::optional<std::chrono::milliseconds> RetryHint(
    const grpc::Status& status, const std::multimap<grpc::string_ref, grpc::string_ref>& trailers) {
  if (auto delay = RetryInfoDelay(status)) return delay;
  if (auto delay = TrailerDelay(trailers, "grpc-retry-pushback-ms")) return delay;
  return TrailerDelay(trailers, "grasp-retry-after-ms");
}

}  // namespace grasp::client

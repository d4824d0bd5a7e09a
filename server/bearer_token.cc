#include "server/bearer_token.h"

#include <algorithm>
#include <cctype>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "server/error_status.h"

namespace grasp::server {
namespace {

bool ConstantTimeEquals(std::string_view a, std::string_view b) {
  unsigned char difference = a.size() == b.size() ? 0 : 1;
  for (size_t i = 0; i < a.size(); ++i) {
    difference |= static_cast<unsigned char>(a[i] ^ (i < b.size() ? b[i] : 0));
  }
  return difference == 0;
}

}  // namespace

std::optional<grpc::Status> CheckBearerToken(
    const std::multimap<grpc::string_ref, grpc::string_ref>& metadata,
    const std::string& expected) {
  if (expected.empty()) return std::nullopt;
  const auto it = metadata.find("authorization");
  if (it == metadata.end()) {
    return ErrorStatus(grpc::StatusCode::UNAUTHENTICATED, "missing authorization: Bearer <token>",
                       error_reason::kTokenMissing);
  }
  const std::string_view value(it->second.data(), it->second.size());
  // The scheme is case-insensitive (RFC 7235: "bearer" is "Bearer"); the token is not.
  constexpr std::string_view kPrefix = "bearer ";
  const bool scheme = value.size() >= kPrefix.size() &&
                      std::equal(kPrefix.begin(), kPrefix.end(), value.begin(), [](char a, char b) {
                        return a == std::tolower(static_cast<unsigned char>(b));
                      });
  if (!scheme || !ConstantTimeEquals(value.substr(kPrefix.size()), expected)) {
    return ErrorStatus(grpc::StatusCode::UNAUTHENTICATED, "invalid bearer token",
                       error_reason::kTokenInvalid);
  }
  return std::nullopt;
}

std::string ReadTokenFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read the token file " + path);
  std::ostringstream text;
  text << in.rdbuf();
  std::string token = text.str();
  while (!token.empty() && std::isspace(static_cast<unsigned char>(token.back()))) token.pop_back();
  if (token.empty()) throw std::runtime_error("the token file " + path + " holds no token");
  return token;
}

}  // namespace grasp::server

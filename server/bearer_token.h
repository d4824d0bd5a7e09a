#pragma once
/// @file
/// Bearer-token authentication of grasp.v1 calls: "authorization: Bearer <token>" metadata.

#include <grpcpp/support/status.h>
#include <grpcpp/support/string_ref.h>

#include <map>
#include <optional>
#include <string>

namespace grasp::server {

/// UNAUTHENTICATED unless `metadata` carries "authorization: Bearer <expected>" (the scheme in any
/// case, the token compared in time independent of where the tokens differ); nullopt when it does.
/// An empty `expected` accepts all.
std::optional<grpc::Status> CheckBearerToken(
    const std::multimap<grpc::string_ref, grpc::string_ref>& metadata, const std::string& expected);

/// The token in a file: its content without trailing white space.
/// @throws std::runtime_error when the file cannot be read or holds no token.
std::string ReadTokenFile(const std::string& path);

}  // namespace grasp::server

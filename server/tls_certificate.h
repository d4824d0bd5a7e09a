#pragma once
/// @file
/// When the server's TLS certificate expires, read at start so that an expired or soon-expiring
/// certificate is said in the log before clients fail their handshakes.

#include <chrono>
#include <optional>
#include <string>

namespace grasp::server {

/// The notAfter time of the first certificate in a PEM text (the leaf of a chain), or nullopt
/// when the text holds no certificate OpenSSL can parse.
std::optional<std::chrono::system_clock::time_point> CertificateNotAfter(const std::string& pem);

/// The warning to log for a certificate valid until `not_after` at time `now`: "expired D days
/// ago", "expires in D days" when within `horizon` (30 days by default), or empty.
std::string ExpiryWarning(std::chrono::system_clock::time_point not_after,
                          std::chrono::system_clock::time_point now,
                          std::chrono::hours horizon = std::chrono::hours(24 * 30));

}  // namespace grasp::server

// The certificate expiry the server reports at start.
#include "server/tls_certificate.h"

#include <gtest/gtest.h>

namespace grasp::server {
namespace {

using std::chrono::hours;

TEST(TlsCertificate, ExpiryWarningsAreSaidInWholeDays) {
  const auto now = std::chrono::system_clock::now();
  EXPECT_EQ(ExpiryWarning(now + hours(24 * 31), now), "");
  EXPECT_EQ(ExpiryWarning(now + hours(24 * 29 + 1), now), "expires in 29 days");
  EXPECT_EQ(ExpiryWarning(now + hours(5), now), "expires in 0 days");
  EXPECT_EQ(ExpiryWarning(now - hours(24 * 3 + 1), now), "expired 3 days ago");
  EXPECT_EQ(ExpiryWarning(now + hours(24 * 5), now, hours(24 * 2)), "");  // a shorter horizon
}

TEST(TlsCertificate, TextWithoutACertificateHasNoExpiry) {
  EXPECT_FALSE(CertificateNotAfter("").has_value());
  EXPECT_FALSE(
      CertificateNotAfter("-----BEGIN CERTIFICATE-----\nnot base64\n-----END CERTIFICATE-----\n")
          .has_value());
}

}  // namespace
}  // namespace grasp::server

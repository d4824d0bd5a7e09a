#include "server/tls_certificate.h"

#include <openssl/asn1.h>
#include <openssl/bio.h>
#include <openssl/err.h>
#include <openssl/pem.h>
#include <openssl/x509.h>

#include <algorithm>
#include <cmath>
#include <ctime>
#include <memory>

namespace grasp::server {

std::optional<std::chrono::system_clock::time_point> CertificateNotAfter(const std::string& pem) {
  const std::unique_ptr<BIO, decltype(&BIO_free)> bio(
      BIO_new_mem_buf(pem.data(), static_cast<int>(pem.size())), &BIO_free);
  if (!bio) return std::nullopt;
  const std::unique_ptr<X509, decltype(&X509_free)> certificate(
      PEM_read_bio_X509(bio.get(), nullptr, nullptr, nullptr), &X509_free);
  if (!certificate) {
    ERR_clear_error();  // leave no OpenSSL error queued for gRPC to find
    return std::nullopt;
  }
  std::tm tm{};
  if (ASN1_TIME_to_tm(X509_get0_notAfter(certificate.get()), &tm) != 1) return std::nullopt;
  // system_clock counts nanoseconds in 64 bits (to the year 2262); "never expires" certificates
  // say 9999-12-31. Any date past 2200 is far enough to warn about nothing.
  constexpr std::time_t kYear2200 = 7258118400;
  return std::chrono::system_clock::from_time_t(std::min(timegm(&tm), kYear2200));
}

std::string ExpiryWarning(std::chrono::system_clock::time_point not_after,
                          std::chrono::system_clock::time_point now, std::chrono::hours horizon) {
  const double days = std::chrono::duration<double, std::ratio<86400>>(not_after - now).count();
  auto whole = [](double d) { return std::to_string(static_cast<long>(std::floor(d))); };
  if (days < 0.0) return "expired " + whole(-days) + " days ago";
  if (not_after - now < horizon) return "expires in " + whole(days) + " days";
  return "";
}

}  // namespace grasp::server

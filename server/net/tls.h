#pragma once

// TLS for the server: the server's OpenSSL context from a certificate and key, and a
// self-signed certificate for a lab (`bh4-teleop cert`).

#include <boost/asio/ssl/context.hpp>
#include <chrono>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

namespace teleop::server::net {

/// The server's TLS context: TLS 1.2 at least, forward-secret AEAD ciphers only, the
/// certificate chain and private key from PEM files. Throws std::runtime_error naming the
/// file and OpenSSL's reason if either cannot be loaded or they do not match.
std::unique_ptr<boost::asio::ssl::context> MakeServerTlsContext(const std::filesystem::path& cert,
                                                                const std::filesystem::path& key);

/// What a self-signed certificate covers and for how long.
struct CertificateRequest {
  std::vector<std::string> hosts;  ///< DNS names or IP addresses (subjectAltName); first = CN
  std::chrono::hours valid_for{24 * 365};
  std::chrono::hours starts_ago{1};  ///< notBefore this long before now (clock skew)
};

/// Writes `dir`/cert.pem and `dir`/key.pem (an ECDSA P-256 key, mode 0600): a self-signed
/// server certificate for `request.hosts`. Throws std::invalid_argument for no hosts or a
/// host that is neither a DNS name nor an IP address, std::runtime_error if a file cannot be
/// written. Returns the certificate's SHA-256 fingerprint ("AB:CD:...").
std::string WriteSelfSignedCertificate(const std::filesystem::path& dir,
                                       const CertificateRequest& request);

}  // namespace teleop::server::net

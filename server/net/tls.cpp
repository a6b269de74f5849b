#include "server/net/tls.h"

#include <fcntl.h>
#include <openssl/bn.h>
#include <openssl/err.h>
#include <openssl/evp.h>
#include <openssl/pem.h>
#include <openssl/rand.h>
#include <openssl/ssl.h>
#include <openssl/x509.h>
#include <openssl/x509v3.h>
#include <sys/stat.h>
#include <unistd.h>

#include <boost/asio/ip/address.hpp>
#include <cstdio>
#include <regex>
#include <stdexcept>

namespace teleop::server::net {

namespace ssl = boost::asio::ssl;

namespace {

// TLS 1.2 suites with ECDHE and an AEAD; TLS 1.3's own suites are all modern.
constexpr const char* kTls12Ciphers =
    "ECDHE-ECDSA-AES128-GCM-SHA256:ECDHE-RSA-AES128-GCM-SHA256:"
    "ECDHE-ECDSA-AES256-GCM-SHA384:ECDHE-RSA-AES256-GCM-SHA384:"
    "ECDHE-ECDSA-CHACHA20-POLY1305:ECDHE-RSA-CHACHA20-POLY1305";

std::string OpenSslError() {
  const unsigned long code = ERR_get_error();
  ERR_clear_error();
  if (code == 0) return "unknown OpenSSL error";
  char text[256];
  ERR_error_string_n(code, text, sizeof text);
  return text;
}

struct KeyFree {
  void operator()(EVP_PKEY* key) const { EVP_PKEY_free(key); }
};
struct CertFree {
  void operator()(X509* cert) const { X509_free(cert); }
};
struct FileClose {
  void operator()(FILE* file) const { std::fclose(file); }
};

bool IsIpAddress(const std::string& host) {
  boost::system::error_code ec;
  boost::asio::ip::make_address(host, ec);
  return !ec;
}

bool IsDnsName(const std::string& host) {
  static const std::regex kName(
      R"(^(\*\.)?([A-Za-z0-9]([A-Za-z0-9-]{0,61}[A-Za-z0-9])?)(\.[A-Za-z0-9]([A-Za-z0-9-]{0,61}[A-Za-z0-9])?)*$)");
  return host.size() <= 253 && std::regex_match(host, kName);
}

void AddExtension(X509* cert, int nid, const std::string& value) {
  X509V3_CTX context;
  X509V3_set_ctx_nodb(&context);
  X509V3_set_ctx(&context, cert, cert, nullptr, nullptr, 0);
  X509_EXTENSION* extension = X509V3_EXT_conf_nid(nullptr, &context, nid, value.c_str());
  if (extension == nullptr) throw std::runtime_error("certificate extension: " + OpenSslError());
  X509_add_ext(cert, extension, -1);
  X509_EXTENSION_free(extension);
}

std::unique_ptr<FILE, FileClose> OpenForWrite(const std::filesystem::path& path, mode_t mode) {
  // Created with its mode (never readable by others, not even for a moment).
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, mode);
  std::FILE* file = fd < 0 ? nullptr : ::fdopen(fd, "wb");
  if (file == nullptr) {
    if (fd >= 0) ::close(fd);
    throw std::runtime_error("cannot write " + path.string());
  }
  ::fchmod(fd, mode);  // an existing file keeps its mode otherwise
  return std::unique_ptr<FILE, FileClose>(file);
}

}  // namespace

std::unique_ptr<ssl::context> MakeServerTlsContext(const std::filesystem::path& cert,
                                                   const std::filesystem::path& key) {
  auto context = std::make_unique<ssl::context>(ssl::context::tls_server);
  context->set_options(ssl::context::default_workarounds | ssl::context::no_sslv2 |
                       ssl::context::no_sslv3 | ssl::context::no_tlsv1 | ssl::context::no_tlsv1_1 |
                       ssl::context::single_dh_use);
  SSL_CTX* native = context->native_handle();
  SSL_CTX_set_min_proto_version(native, TLS1_2_VERSION);
  SSL_CTX_set_cipher_list(native, kTls12Ciphers);
  SSL_CTX_set_options(
      native, SSL_OP_NO_COMPRESSION | SSL_OP_NO_RENEGOTIATION | SSL_OP_CIPHER_SERVER_PREFERENCE);
  ERR_clear_error();
  if (SSL_CTX_use_certificate_chain_file(native, cert.c_str()) != 1)
    throw std::runtime_error("--tls-cert " + cert.string() + ": " + OpenSslError());
  if (SSL_CTX_use_PrivateKey_file(native, key.c_str(), SSL_FILETYPE_PEM) != 1)
    throw std::runtime_error("--tls-key " + key.string() + ": " + OpenSslError());
  if (SSL_CTX_check_private_key(native) != 1)
    throw std::runtime_error("--tls-key " + key.string() + " does not match --tls-cert " +
                             cert.string());
  return context;
}

std::string WriteSelfSignedCertificate(const std::filesystem::path& dir,
                                       const CertificateRequest& request) {
  if (request.hosts.empty()) throw std::invalid_argument("cert: give at least one --host");
  std::string alt_names;
  for (const std::string& host : request.hosts) {
    const bool ip = IsIpAddress(host);
    if (!ip && !IsDnsName(host))
      throw std::invalid_argument("cert: --host '" + host + "' is not a DNS name or IP address");
    alt_names += (alt_names.empty() ? "" : ",") + std::string(ip ? "IP:" : "DNS:") + host;
  }
  std::unique_ptr<EVP_PKEY, KeyFree> key(EVP_EC_gen("P-256"));
  if (!key) throw std::runtime_error("cert: key generation failed: " + OpenSslError());
  std::unique_ptr<X509, CertFree> cert(X509_new());
  X509_set_version(cert.get(), 2);
  unsigned char serial[16];
  if (RAND_bytes(serial, sizeof serial) != 1)
    throw std::runtime_error("cert: no random serial: " + OpenSslError());
  serial[0] &= 0x7F;  // a positive serial
  BIGNUM* number = BN_bin2bn(serial, static_cast<int>(sizeof serial), nullptr);
  BN_to_ASN1_INTEGER(number, X509_get_serialNumber(cert.get()));
  BN_free(number);
  const long starts_ago = static_cast<long>(
      std::chrono::duration_cast<std::chrono::seconds>(request.starts_ago).count());
  const long valid_for = static_cast<long>(
      std::chrono::duration_cast<std::chrono::seconds>(request.valid_for).count());
  X509_gmtime_adj(X509_getm_notBefore(cert.get()), -starts_ago);
  X509_gmtime_adj(X509_getm_notAfter(cert.get()), valid_for - starts_ago);
  X509_NAME* name = X509_get_subject_name(cert.get());
  X509_NAME_add_entry_by_txt(name, "O", MBSTRING_UTF8,
                             reinterpret_cast<const unsigned char*>("bh4-teleop"), -1, -1, 0);
  X509_NAME_add_entry_by_txt(name, "CN", MBSTRING_UTF8,
                             reinterpret_cast<const unsigned char*>(request.hosts[0].c_str()), -1,
                             -1, 0);
  X509_set_issuer_name(cert.get(), name);
  X509_set_pubkey(cert.get(), key.get());
  AddExtension(cert.get(), NID_basic_constraints, "critical,CA:FALSE");
  AddExtension(cert.get(), NID_key_usage, "critical,digitalSignature");
  AddExtension(cert.get(), NID_ext_key_usage, "serverAuth");
  AddExtension(cert.get(), NID_subject_key_identifier, "hash");
  AddExtension(cert.get(), NID_subject_alt_name, alt_names);
  if (X509_sign(cert.get(), key.get(), EVP_sha256()) == 0)
    throw std::runtime_error("cert: signing failed: " + OpenSslError());

  std::filesystem::create_directories(dir);
  {
    auto file = OpenForWrite(dir / "key.pem", 0600);
    if (PEM_write_PrivateKey(file.get(), key.get(), nullptr, nullptr, 0, nullptr, nullptr) != 1)
      throw std::runtime_error("cannot write " + (dir / "key.pem").string());
  }
  {
    auto file = OpenForWrite(dir / "cert.pem", 0644);
    if (PEM_write_X509(file.get(), cert.get()) != 1)
      throw std::runtime_error("cannot write " + (dir / "cert.pem").string());
  }
  unsigned char digest[EVP_MAX_MD_SIZE];
  unsigned int length = 0;
  X509_digest(cert.get(), EVP_sha256(), digest, &length);
  std::string fingerprint;
  char byte[4];
  for (unsigned int i = 0; i < length; ++i) {
    std::snprintf(byte, sizeof byte, i == 0 ? "%02X" : ":%02X", digest[i]);
    fingerprint += byte;
  }
  return fingerprint;
}

}  // namespace teleop::server::net

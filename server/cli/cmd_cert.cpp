#include <iostream>

#include "server/cli/args.h"
#include "server/cli/commands.h"
#include "server/net/tls.h"

namespace teleop::server::cli {

int RunCert(const std::vector<std::string>& words) {
  const Args args(words, {"output", "host", "days"});
  net::CertificateRequest request;
  for (const std::string& value : args.GetAll("host")) {
    size_t start = 0;
    while (start <= value.size()) {  // --host a,b as well as --host a --host b
      const size_t comma = value.find(',', start);
      const std::string host = value.substr(start, comma - start);
      if (!host.empty()) request.hosts.push_back(host);
      if (comma == std::string::npos) break;
      start = comma + 1;
    }
  }
  if (request.hosts.empty()) request.hosts = {"localhost", "127.0.0.1", "::1"};
  const int days = args.GetInt("days", 365);
  if (days < 1 || days > 825) throw std::invalid_argument("--days must be 1..825");
  request.valid_for = std::chrono::hours(24 * days);
  const std::filesystem::path dir = args.Require("output");
  const std::string fingerprint = net::WriteSelfSignedCertificate(dir, request);
  std::cout << "bh4-teleop cert: wrote " << (dir / "cert.pem").string() << " and "
            << (dir / "key.pem").string() << " (self-signed, " << days << " days, for";
  for (const std::string& host : request.hosts) std::cout << " " << host;
  std::cout << ")\n  SHA-256 " << fingerprint << "\n  serve with: bh4-teleop serve --tls-cert "
            << (dir / "cert.pem").string() << " --tls-key " << (dir / "key.pem").string()
            << "\n  trust it in Chromium/Firefox on Linux: certutil -d sql:$HOME/.pki/nssdb -A "
               "-t P,, -n bh4-teleop -i "
            << (dir / "cert.pem").string() << "\n";
  return 0;
}

}  // namespace teleop::server::cli

#include "server/net/security_headers.h"

#include <openssl/evp.h>

#include <fstream>
#include <sstream>

namespace teleop::server::net {

namespace http = boost::beast::http;

namespace {

std::string Sha256Base64(std::string_view text) {
  unsigned char digest[EVP_MAX_MD_SIZE];
  unsigned int length = 0;
  EVP_Digest(text.data(), text.size(), digest, &length, EVP_sha256(), nullptr);
  std::string encoded(4 * ((length + 2) / 3) + 1, '\0');
  const int written = EVP_EncodeBlock(reinterpret_cast<unsigned char*>(encoded.data()), digest,
                                      static_cast<int>(length));
  encoded.resize(static_cast<size_t>(written));
  return encoded;
}

}  // namespace

std::vector<std::string> InlineScriptHashes(std::string_view html) {
  std::vector<std::string> hashes;
  size_t at = 0;
  while ((at = html.find("<script", at)) != std::string_view::npos) {
    const size_t open_end = html.find('>', at);
    if (open_end == std::string_view::npos) break;
    const std::string_view tag = html.substr(at, open_end - at);
    const size_t close = html.find("</script>", open_end);
    if (close == std::string_view::npos) break;
    if (tag.find(" src=") == std::string_view::npos)
      hashes.push_back("'sha256-" + Sha256Base64(html.substr(open_end + 1, close - open_end - 1)) +
                       "'");
    at = close;
  }
  return hashes;
}

std::vector<std::string> PageScriptHashes(const std::filesystem::path& web_dir) {
  std::ifstream in(web_dir / "index.html", std::ios::binary);
  if (!in) return {};
  std::ostringstream html;
  html << in.rdbuf();
  return InlineScriptHashes(html.str());
}

std::string ContentSecurityPolicy(std::string_view host,
                                  const std::vector<std::string>& inline_script_hashes) {
  std::string scripts = "script-src 'self'";
  for (const std::string& hash : inline_script_hashes) scripts += " " + hash;
  std::string connect = "connect-src 'self'";
  if (!host.empty() && host.find_first_of(" ;,'\"") == std::string_view::npos) {
    connect += " ws://" + std::string(host) + " wss://" + std::string(host);
  }
  return "default-src 'self'; " + scripts + "; style-src 'self'; img-src 'self' blob: data:; " +
         connect +
         "; font-src 'self'; object-src 'none'; base-uri 'none'; form-action 'self'; "
         "frame-ancestors 'none'";
}

void SetSecurityHeaders(http::fields& fields, std::string_view host,
                        const std::vector<std::string>& inline_script_hashes) {
  fields.set("Content-Security-Policy", ContentSecurityPolicy(host, inline_script_hashes));
  fields.set("X-Content-Type-Options", "nosniff");
  fields.set("Referrer-Policy", "no-referrer");
  fields.set("X-Frame-Options", "DENY");
}

}  // namespace teleop::server::net

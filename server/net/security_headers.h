#pragma once

// The headers every response carries (a page that runs only its own scripts, never framed,
// never leaking its URL to another site).

#include <boost/beast/http/fields.hpp>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace teleop::server::net {

/// "'sha256-BASE64'" of the text of each inline <script>...</script> of `html` (the page's
/// import map), for a Content-Security-Policy that allows those and no other inline script.
std::vector<std::string> InlineScriptHashes(std::string_view html);

/// InlineScriptHashes of `web_dir`/index.html (none if it cannot be read).
std::vector<std::string> PageScriptHashes(const std::filesystem::path& web_dir);

/// The page's Content-Security-Policy: scripts, styles, fonts and fetches from its own origin
/// only (plus `inline_script_hashes`), images also from blob: and data: (mesh textures, the
/// icon), WebSockets to `host` (the request's Host header; 'self' alone when empty), no
/// plugins, no <base>, never framed (frame-ancestors 'none').
std::string ContentSecurityPolicy(std::string_view host,
                                  const std::vector<std::string>& inline_script_hashes);

/// Sets Content-Security-Policy, X-Content-Type-Options: nosniff, Referrer-Policy: no-referrer
/// and X-Frame-Options: DENY on `fields`.
void SetSecurityHeaders(boost::beast::http::fields& fields, std::string_view host,
                        const std::vector<std::string>& inline_script_hashes);

}  // namespace teleop::server::net

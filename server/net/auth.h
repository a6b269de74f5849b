#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace teleop::server::net {

/// A fresh operator token: 32 lowercase hex characters from std::random_device.
std::string GenerateToken();

/// Compares two tokens in time that depends only on their lengths, never on where
/// they first differ. An empty `expected` matches nothing.
bool TokensEqual(std::string_view given, std::string_view expected);

/// The TOKEN of an `Authorization: Bearer TOKEN` header value; empty if the value
/// is not a bearer credential.
std::string BearerToken(std::string_view authorization);

/// The value of `key` in a URL query string ("a=1&token=x"), percent-decoded;
/// empty if absent.
std::string QueryValue(std::string_view query, std::string_view key);

/// Whether `address` ("127.0.0.1", "::1", "localhost") is a loopback address, i.e. the
/// server bound to it is reachable from this machine only. An unparsable address is not.
bool IsLoopbackAddress(std::string_view address);

/// Whether a control WebSocket may be opened from `origin` (the Origin header, empty
/// if absent). Allowed: no Origin (non-browser clients), an Origin whose host:port
/// equals `host` (the request's Host header, i.e. the same server), or one listed in
/// `extra_allowed` (full origins such as "http://example.org:8080").
bool OriginAllowed(std::string_view origin, std::string_view host,
                   const std::vector<std::string>& extra_allowed);

}  // namespace teleop::server::net

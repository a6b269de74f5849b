#include "server/net/auth.h"

#include <algorithm>
#include <boost/asio/ip/address.hpp>
#include <cctype>
#include <random>

#include "server/net/static_files.h"

namespace teleop::server::net {

std::string GenerateToken() {
  std::random_device device;
  static constexpr char kHex[] = "0123456789abcdef";
  std::string token;
  token.reserve(32);
  while (token.size() < 32) {
    const unsigned int word = device();
    for (int shift = 0; shift < 32 && token.size() < 32; shift += 4)
      token += kHex[(word >> shift) & 0xF];
  }
  return token;
}

bool TokensEqual(std::string_view given, std::string_view expected) {
  if (expected.empty()) return false;
  // Walk all of `expected` whatever `given` holds, accumulating differences.
  unsigned int difference = given.size() == expected.size() ? 0u : 1u;
  for (size_t i = 0; i < expected.size(); ++i) {
    const unsigned char a = i < given.size() ? static_cast<unsigned char>(given[i]) : 0u;
    difference |= a ^ static_cast<unsigned char>(expected[i]);
  }
  return difference == 0;
}

std::string BearerToken(std::string_view authorization) {
  constexpr std::string_view kScheme = "bearer ";
  if (authorization.size() <= kScheme.size()) return {};
  for (size_t i = 0; i < kScheme.size(); ++i) {
    if (std::tolower(static_cast<unsigned char>(authorization[i])) != kScheme[i]) return {};
  }
  std::string_view token = authorization.substr(kScheme.size());
  while (!token.empty() && (token.front() == ' ' || token.front() == '\t')) token.remove_prefix(1);
  while (!token.empty() && (token.back() == ' ' || token.back() == '\t')) token.remove_suffix(1);
  return std::string(token);
}

std::string QueryValue(std::string_view query, std::string_view key) {
  while (!query.empty()) {
    const size_t amp = query.find('&');
    const std::string_view pair = query.substr(0, amp);
    const size_t eq = pair.find('=');
    if (pair.substr(0, eq) == key) {
      const auto decoded = PercentDecode(eq == std::string_view::npos ? "" : pair.substr(eq + 1));
      return decoded.value_or("");
    }
    if (amp == std::string_view::npos) break;
    query.remove_prefix(amp + 1);
  }
  return {};
}

bool IsLoopbackAddress(std::string_view address) {
  if (address == "localhost") return true;
  boost::system::error_code ec;
  const auto parsed = boost::asio::ip::make_address(std::string(address), ec);
  return !ec && parsed.is_loopback();
}

bool OriginAllowed(std::string_view origin, std::string_view host,
                   const std::vector<std::string>& extra_allowed) {
  if (origin.empty()) return true;
  if (std::find(extra_allowed.begin(), extra_allowed.end(), origin) != extra_allowed.end())
    return true;
  for (const std::string_view scheme : {"http://", "https://"}) {
    if (origin.substr(0, scheme.size()) == scheme) {
      return !host.empty() && origin.substr(scheme.size()) == host;
    }
  }
  return false;
}

}  // namespace teleop::server::net

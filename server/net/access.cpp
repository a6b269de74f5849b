#include "server/net/access.h"

#include <openssl/evp.h>
#include <openssl/hmac.h>

#include <cctype>

#include "server/net/auth.h"

namespace teleop::server::net {

namespace {

int64_t ToNs(std::chrono::seconds seconds) {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(seconds).count();
}

constexpr size_t kMaxTrackedAddresses = 4096;  // bounds the failure table under a flood
constexpr size_t kMaxSessions = 4096;          // ended sessions remembered

}  // namespace

Access::Access(Options options) : options_(std::move(options)) {}

std::optional<Role> Access::RoleOf(Grant grant) {
  switch (grant) {
    case Grant::kOperator:
      return Role::kOperator;
    case Grant::kObserver:
      return Role::kObserver;
    case Grant::kNone:
      break;
  }
  return std::nullopt;
}

bool Access::RefuseIfLimitedLocked(const std::string& address, int64_t now_ns, Check& check) {
  if (!LimitedLocked(address, now_ns, check.retry_after_s)) return false;
  check.status = 429;
  check.message = "too many failed attempts from " + address + ": retry in " +
                  std::to_string(check.retry_after_s) + " s";
  return true;
}

bool Access::LimitedLocked(const std::string& address, int64_t now_ns, int& retry_after_s) {
  const auto it = failures_.find(address);
  if (it == failures_.end()) return false;
  const int64_t window_end = it->second.window_start_ns + ToNs(options_.failure_window);
  if (now_ns >= window_end) {
    failures_.erase(it);
    return false;
  }
  if (it->second.count < options_.max_failures) return false;
  retry_after_s = static_cast<int>((window_end - now_ns + 999999999) / 1000000000);
  return true;
}

void Access::CountFailureLocked(const std::string& address, int64_t now_ns) {
  if (failures_.size() >= kMaxTrackedAddresses && !failures_.count(address)) {
    // Forget the windows that have passed; if all are live, the oldest goes.
    std::erase_if(failures_, [&](const auto& entry) {
      return now_ns >= entry.second.window_start_ns + ToNs(options_.failure_window);
    });
    if (failures_.size() >= kMaxTrackedAddresses) failures_.erase(failures_.begin());
  }
  Failures& failures = failures_[address];
  if (failures.count == 0) failures.window_start_ns = now_ns;
  ++failures.count;
}

Access::Check Access::Authenticate(const std::string& address, std::string_view token,
                                   std::string_view session, int64_t now_ns) {
  std::lock_guard lock(mutex_);
  Check check;
  if (RefuseIfLimitedLocked(address, now_ns, check)) return check;
  if (!token.empty()) {
    check.by_token = true;
    if (TokensEqual(token, options_.operator_token)) {
      check.grant = Grant::kOperator;
    } else if (!options_.observers_open && TokensEqual(token, options_.observer_token)) {
      check.grant = Grant::kObserver;
    } else {
      check.by_token = false;
      CountFailureLocked(address, now_ns);
      check.status = 403;
      check.message = "wrong token";
    }
    return check;
  }
  if (!session.empty()) {
    if (const auto verified = VerifySessionLocked(session, now_ns)) {
      check.grant = verified->grant;
      check.session_id = verified->nonce;
      return check;
    }
    // An expired, ended or forged cookie is no credential: fall through to what anyone gets.
  }
  if (options_.observers_open) {
    check.grant = Grant::kObserver;
  } else {
    check.status = 401;
    check.message = "this server needs a token (observer or operator)";
  }
  return check;
}

namespace {

// Lower-case hex of `length` bytes.
std::string HexOf(const unsigned char* bytes, unsigned int length) {
  static constexpr char kHex[] = "0123456789abcdef";
  std::string hex;
  for (unsigned int i = 0; i < length; ++i) {
    hex += kHex[bytes[i] >> 4];
    hex += kHex[bytes[i] & 0xF];
  }
  return hex;
}

// Lower-case hex of SHA-512(text), as rosauth computes a MAC.
std::string Sha512Hex(const std::string& text) {
  unsigned char digest[EVP_MAX_MD_SIZE];
  unsigned int length = 0;
  EVP_Digest(text.data(), text.size(), digest, &length, EVP_sha512(), nullptr);
  return HexOf(digest, length);
}

std::string RosAuthMac(const std::string& secret, const Access::RosAuth& auth) {
  return Sha512Hex(secret + auth.client + auth.dest + auth.rand + std::to_string(auth.t_s) +
                   auth.level + std::to_string(auth.end_s));
}

}  // namespace

Access::Check Access::AuthenticateRosAuth(const std::string& address, const RosAuth& auth,
                                          int64_t now_ns) {
  std::lock_guard lock(mutex_);
  Check check;
  if (RefuseIfLimitedLocked(address, now_ns, check)) return check;
  const int64_t now_s = now_ns / 1000000000;
  std::string mac = auth.mac;
  for (char& c : mac) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  const bool in_time = auth.t_s <= now_s + kRosAuthSkew.count() && now_s <= auth.end_s;
  if (in_time && !options_.operator_token.empty() &&
      TokensEqual(mac, RosAuthMac(options_.operator_token, auth))) {
    check.grant = Grant::kOperator;
  } else if (in_time && !options_.observers_open && !options_.observer_token.empty() &&
             TokensEqual(mac, RosAuthMac(options_.observer_token, auth))) {
    check.grant = Grant::kObserver;
  } else {
    CountFailureLocked(address, now_ns);
    check.status = 403;
    check.message = in_time
                        ? "wrong MAC: not made with a token of this server"
                        : "expired MAC: now (" + std::to_string(now_s) + " s) is outside t..end";
    return check;
  }
  check.by_token = true;
  return check;
}

std::string Access::SessionMac(std::string_view payload) const {
  // The key is both tokens: a server restarted with the same tokens keeps its sessions, a
  // new token ends them all.
  const std::string key =
      "bh4-session\n" + options_.operator_token + "\n" + options_.observer_token;
  unsigned char mac[EVP_MAX_MD_SIZE];
  unsigned int length = 0;
  HMAC(EVP_sha256(), key.data(), static_cast<int>(key.size()),
       reinterpret_cast<const unsigned char*>(payload.data()), payload.size(), mac, &length);
  return HexOf(mac, length);
}

std::optional<Access::SessionCookie> Access::VerifySessionLocked(std::string_view cookie,
                                                                 int64_t now_ns) const {
  // GRANT.EXPIRES_S.NONCE.MAC
  const size_t last_dot = cookie.rfind('.');
  if (last_dot == std::string_view::npos || cookie.size() > 256) return std::nullopt;
  const std::string_view payload = cookie.substr(0, last_dot);
  if (!TokensEqual(cookie.substr(last_dot + 1), SessionMac(payload))) return std::nullopt;
  const size_t first = payload.find('.');
  const size_t second = payload.find('.', first + 1);
  if (first != 1 || second == std::string_view::npos) return std::nullopt;
  SessionCookie parsed;
  if (payload[0] == 'o')
    parsed.grant = Grant::kOperator;
  else if (payload[0] == 'r')
    parsed.grant = Grant::kObserver;
  else
    return std::nullopt;
  int64_t expires_s = 0;
  try {
    expires_s = std::stoll(std::string(payload.substr(2, second - 2)));
  } catch (const std::exception&) {
    return std::nullopt;
  }
  parsed.nonce = std::string(payload.substr(second + 1));
  if (expires_s * 1000000000 <= now_ns || revoked_.count(parsed.nonce)) return std::nullopt;
  return parsed;
}

std::string Access::StartSession(Grant grant, int64_t now_ns) {
  const int64_t expires_s = (now_ns + ToNs(options_.session_ttl)) / 1000000000;
  const std::string payload = std::string(grant == Grant::kOperator ? "o" : "r") + "." +
                              std::to_string(expires_s) + "." + GenerateToken().substr(0, 16);
  return payload + "." + SessionMac(payload);
}

bool Access::EndSession(std::string_view session, int64_t now_ns) {
  std::lock_guard lock(mutex_);
  const auto verified = VerifySessionLocked(session, now_ns);
  if (!verified) return false;
  if (revoked_.size() >= kMaxSessions) revoked_.erase(revoked_.begin());
  revoked_.insert(verified->nonce);
  return true;
}

bool Access::AdmitConnection(const std::string& address) {
  std::lock_guard lock(mutex_);
  int& count = connections_[address];
  if (count >= options_.max_connections_per_address) return false;
  ++count;
  return true;
}

void Access::ReleaseConnection(const std::string& address) {
  std::lock_guard lock(mutex_);
  const auto it = connections_.find(address);
  if (it == connections_.end()) return;
  if (--it->second <= 0) connections_.erase(it);
}

}  // namespace teleop::server::net

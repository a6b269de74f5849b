#include "server/net/access.h"

#include "server/net/auth.h"

namespace teleop::server::net {

namespace {

int64_t ToNs(std::chrono::seconds seconds) {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(seconds).count();
}

constexpr size_t kMaxTrackedAddresses = 4096;  // bounds the failure table under a flood
constexpr size_t kMaxSessions = 1024;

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
  if (LimitedLocked(address, now_ns, check.retry_after_s)) {
    check.status = 429;
    check.message = "too many failed attempts from " + address + ": retry in " +
                    std::to_string(check.retry_after_s) + " s";
    return check;
  }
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
    const auto it = sessions_.find(session);
    if (it != sessions_.end() && it->second.expires_ns > now_ns) {
      check.grant = it->second.grant;
      check.session_id = it->second.public_id;
      return check;
    }
    if (it != sessions_.end()) sessions_.erase(it);
    // An expired or unknown cookie is no credential: fall through to what anyone gets.
  }
  if (options_.observers_open) {
    check.grant = Grant::kObserver;
  } else {
    check.status = 401;
    check.message = "this server needs a token (observer or operator)";
  }
  return check;
}

std::string Access::StartSession(Grant grant, int64_t now_ns) {
  std::string value = GenerateToken();
  std::lock_guard lock(mutex_);
  if (sessions_.size() >= kMaxSessions) {
    std::erase_if(sessions_,
                  [now_ns](const auto& entry) { return entry.second.expires_ns <= now_ns; });
    if (sessions_.size() >= kMaxSessions) sessions_.erase(sessions_.begin());
  }
  sessions_[value] = {grant, now_ns + ToNs(options_.session_ttl), GenerateToken().substr(0, 12)};
  return value;
}

bool Access::EndSession(std::string_view session) {
  std::lock_guard lock(mutex_);
  const auto it = sessions_.find(session);
  if (it == sessions_.end()) return false;
  sessions_.erase(it);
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

#pragma once

#include <chrono>
#include <cstdint>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <string_view>

#include "server/api/services.h"

namespace teleop::server::net {

/// Who may do what (DESIGN.md §7): the operator token, the observer token (when observers
/// need one), browser sessions (a cookie for a token POSTed once), and the limits on failed
/// attempts and connections per client address. Thread-safe; stamps are steady-clock ns.
class Access {
 public:
  struct Options {
    std::string operator_token;                   ///< empty: no one has control
    std::string observer_token;                   ///< used only if !observers_open
    bool observers_open = true;                   ///< anyone who reaches the port may read
    std::chrono::seconds session_ttl{12 * 3600};  ///< a browser session lasts this long
    int max_failures = 10;                        ///< failed authentications per address per window
    std::chrono::seconds failure_window{60};
    int max_connections_per_address = 256;
  };
  /// What a credential earns.
  enum class Grant { kNone, kObserver, kOperator };
  /// The outcome of checking a request's credentials.
  struct Check {
    Grant grant = Grant::kNone;
    int status = 200;        ///< 200, or 401 (none given and needed), 403 (wrong), 429 (limited)
    int retry_after_s = 0;   ///< with 429
    std::string message;     ///< why, for the error reply (never the credential)
    std::string session_id;  ///< a browser session's public id (not its cookie), or empty
    bool by_token = false;   ///< a token (not a cookie, not open access) earned the grant
  };

  /// rosbridge's `auth` op as rosauth defines it: `mac` is the hex SHA-512 of
  /// secret + client + dest + rand + t + level + end (t and end in whole seconds of the Unix
  /// epoch), the secret being the operator token or (when observers need one) the observer
  /// token. Valid from t - kRosAuthSkew to end.
  struct RosAuth {
    std::string mac, client, dest, rand, level;
    int64_t t_s = 0, end_s = 0;
  };
  /// How far a rosauth `t` may be ahead of this server's clock (clients' clocks drift).
  static constexpr std::chrono::seconds kRosAuthSkew{60};

  explicit Access(Options options);

  /// Checks the credentials of a request from `address` at `now_ns` (wall clock, Unix epoch
  /// ns): a `token` (bearer, rosbridge auth
  /// or query; empty if none) or else a `session` cookie value (empty if none). A wrong one
  /// counts against `address`; once it has had max_failures in the window every check from
  /// it is 429 until the window has passed, right token or not.
  Check Authenticate(const std::string& address, std::string_view token, std::string_view session,
                     int64_t now_ns);
  /// Checks a rosbridge `auth` op from `address` at `now_ns` (wall clock): the grant of the
  /// token its MAC was made with; a wrong or expired one counts against `address` as a wrong
  /// token does (403), and a limited address gets 429.
  Check AuthenticateRosAuth(const std::string& address, const RosAuth& auth, int64_t now_ns);
  /// Starts a browser session with `grant`; returns the cookie value, signed with the tokens
  /// (HMAC-SHA256): GRANT.EXPIRES.NONCE.MAC, so a server restarted with the same tokens
  /// keeps its sessions and a new token ends them. `now_ns`: wall clock (Unix epoch ns).
  std::string StartSession(Grant grant, int64_t now_ns);
  /// Ends the session with cookie value `session` (remembered until restart); returns
  /// whether it was a valid one.
  bool EndSession(std::string_view session, int64_t now_ns);
  /// Admits one more connection from `address`, or returns false (at the limit).
  bool AdmitConnection(const std::string& address);
  /// The connection from `address` closed.
  void ReleaseConnection(const std::string& address);
  /// Whether a reader needs a credential (observers by token).
  bool ObserversNeedToken() const { return !options_.observers_open; }
  const Options& options() const { return options_; }

  /// The role a grant may act as (kNone: none).
  static std::optional<Role> RoleOf(Grant grant);

 private:
  struct Failures {
    int count = 0;
    int64_t window_start_ns = 0;
  };
  struct SessionCookie {
    Grant grant = Grant::kNone;
    std::string nonce;
  };
  std::string SessionMac(std::string_view payload) const;
  std::optional<SessionCookie> VerifySessionLocked(std::string_view cookie, int64_t now_ns) const;
  bool LimitedLocked(const std::string& address, int64_t now_ns, int& retry_after_s);
  // If `address` is limited, makes `check` the 429 that says so and returns true.
  bool RefuseIfLimitedLocked(const std::string& address, int64_t now_ns, Check& check);
  void CountFailureLocked(const std::string& address, int64_t now_ns);

  const Options options_;
  std::mutex mutex_;
  std::map<std::string, Failures> failures_;
  std::set<std::string> revoked_;  // nonces of ended sessions
  std::map<std::string, int> connections_;
};

}  // namespace teleop::server::net

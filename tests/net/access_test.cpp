// The pieces of network access control, without sockets: tokens and sessions, attempt
// limits, the control lease, the audit log, cookies and the page's security headers.
#include "server/net/access.h"

#include <gtest/gtest.h>

#include <cctype>
#include <filesystem>
#include <fstream>

#include "server/net/audit_log.h"
#include "server/net/control_lease.h"
#include "server/net/rest_auth.h"
#include "server/net/security_headers.h"

namespace teleop::server::net {
namespace {

constexpr int64_t kSecond = 1000000000;

Access::Options TokenOptions() {
  Access::Options options;
  options.operator_token = "operator-secret";
  options.observer_token = "observer-secret";
  options.observers_open = false;
  options.max_failures = 5;
  return options;
}

TEST(Access, TokensEarnTheirRolesAndNothingElseDoesWhenObserversNeedOne) {
  Access access(TokenOptions());
  EXPECT_EQ(access.Authenticate("10.0.0.1", "operator-secret", "", 0).grant,
            Access::Grant::kOperator);
  EXPECT_EQ(access.Authenticate("10.0.0.1", "observer-secret", "", 0).grant,
            Access::Grant::kObserver);
  const Access::Check none = access.Authenticate("10.0.0.1", "", "", 0);
  EXPECT_EQ(none.status, 401);
  EXPECT_EQ(none.grant, Access::Grant::kNone);
  const Access::Check wrong = access.Authenticate("10.0.0.1", "guess", "", 0);
  EXPECT_EQ(wrong.status, 403);
  EXPECT_EQ(wrong.message.find("guess"), std::string::npos);  // never echoes the credential
}

TEST(Access, OpenObserversReadWithoutTokenAndTheObserverTokenMeansNothing) {
  Access::Options options = TokenOptions();
  options.observers_open = true;
  Access access(options);
  EXPECT_EQ(access.Authenticate("10.0.0.1", "", "", 0).grant, Access::Grant::kObserver);
  EXPECT_EQ(access.Authenticate("10.0.0.1", "observer-secret", "", 0).status, 403);
}

TEST(Access, FailuresLimitOneAddressUntilTheWindowPassesNotOthers) {
  Access access(TokenOptions());
  for (int i = 0; i < 5; ++i) EXPECT_EQ(access.Authenticate("10.0.0.9", "x", "", i).status, 403);
  const Access::Check limited = access.Authenticate("10.0.0.9", "operator-secret", "", 10);
  EXPECT_EQ(limited.status, 429);  // even the right token, from this address
  EXPECT_GE(limited.retry_after_s, 59);
  EXPECT_LE(limited.retry_after_s, 60);
  EXPECT_EQ(access.Authenticate("10.0.0.8", "operator-secret", "", 10).grant,
            Access::Grant::kOperator);
  EXPECT_EQ(access.Authenticate("10.0.0.9", "operator-secret", "", 61 * kSecond).grant,
            Access::Grant::kOperator);
}

TEST(Access, SessionsCarryTheirGrantUntilEndedOrExpired) {
  Access::Options options = TokenOptions();
  options.session_ttl = std::chrono::seconds(10);
  Access access(options);
  const std::string cookie = access.StartSession(Access::Grant::kOperator, 0);
  EXPECT_EQ(cookie.find("operator-secret"), std::string::npos);
  const Access::Check check = access.Authenticate("10.0.0.1", "", cookie, kSecond);
  EXPECT_EQ(check.grant, Access::Grant::kOperator);
  EXPECT_FALSE(check.session_id.empty());
  EXPECT_EQ(access.Authenticate("10.0.0.1", "", cookie, 11 * kSecond).status, 401);  // expired
  // Forged: an observer cookie turned into an operator one, or a changed expiry.
  std::string forged = access.StartSession(Access::Grant::kObserver, 0);
  forged[0] = 'o';
  EXPECT_EQ(access.Authenticate("10.0.0.1", "", forged, kSecond).status, 401);
  // A server restarted with the same tokens knows the cookie; one with another token does not.
  EXPECT_EQ(Access(TokenOptions()).Authenticate("10.0.0.1", "", cookie, kSecond).grant,
            Access::Grant::kOperator);
  Access::Options other_token = TokenOptions();
  other_token.operator_token = "new-secret";
  EXPECT_EQ(Access(other_token).Authenticate("10.0.0.1", "", cookie, kSecond).status, 401);
  const std::string other = access.StartSession(Access::Grant::kObserver, 0);
  EXPECT_TRUE(access.EndSession(other, kSecond));
  EXPECT_EQ(access.Authenticate("10.0.0.1", "", other, kSecond).status, 401);
}

// rosbridge's auth op: rosauth's MAC, sha512(secret + client + dest + rand + t + level + end)
// in hex; these two were computed with Python's hashlib, as rosauth does.
TEST(Access, RosAuthMacsOfEitherTokenEarnTheirRoleWhileValid) {
  Access access(TokenOptions());
  Access::RosAuth auth{"",      "192.168.1.101", "192.168.1.111", "xyzzy",
                       "admin", 1700000000,      1700003600};
  const int64_t now = 1700000100 * kSecond;
  auth.mac =
      "03c4e2709d13f6f1c4b67276856886d2e361b551bc9c2029cca51ae9ac5352e6d260d4d18a1121f865514bc3e80c"
      "cd218f9151c3cf3d5dfaf9f1b4d74b26cb26";
  Access::Check check = access.AuthenticateRosAuth("10.0.0.1", auth, now);
  EXPECT_EQ(check.status, 200);
  EXPECT_EQ(check.grant, Access::Grant::kOperator);
  Access::RosAuth upper = auth;  // hex digits in either case
  for (char& c : upper.mac) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  EXPECT_EQ(access.AuthenticateRosAuth("10.0.0.1", upper, now).grant, Access::Grant::kOperator);
  Access::RosAuth observer = auth;
  observer.mac =
      "56e13f49b45556f3846b04c68af2b4e813bde19488d2b6ad0fa3e04e218e95403fb9fd3a239a69cde52d0c63bb1c"
      "84a6074be6f36da87fdc297b6a773260e460";
  EXPECT_EQ(access.AuthenticateRosAuth("10.0.0.1", observer, now).grant, Access::Grant::kObserver);

  // Past `end`, before `t` (beyond the allowed skew), another field changed, a wrong secret.
  check = access.AuthenticateRosAuth("10.0.0.2", auth, 1700003601 * kSecond);
  EXPECT_EQ(check.status, 403);
  EXPECT_NE(check.message.find("expired"), std::string::npos);
  EXPECT_EQ(access.AuthenticateRosAuth("10.0.0.2", auth, 1699999000 * kSecond).status, 403);
  Access::RosAuth tampered = auth;
  tampered.level = "user";
  EXPECT_EQ(access.AuthenticateRosAuth("10.0.0.2", tampered, now).status, 403);
  tampered = auth;
  tampered.mac[0] = tampered.mac[0] == '0' ? '1' : '0';
  EXPECT_EQ(access.AuthenticateRosAuth("10.0.0.2", tampered, now).status, 403);
  EXPECT_EQ(access.AuthenticateRosAuth("10.0.0.2", Access::RosAuth{}, now).status, 403);
  // Failures count as wrong tokens do: the fifth limits the address, the right MAC included.
  check = access.AuthenticateRosAuth("10.0.0.2", auth, now);
  EXPECT_EQ(check.status, 429);
  EXPECT_GT(check.retry_after_s, 0);
  EXPECT_EQ(access.AuthenticateRosAuth("10.0.0.1", auth, now).status, 200);

  // Open observers: the observer token means nothing, its MAC neither.
  Access::Options open = TokenOptions();
  open.observers_open = true;
  Access open_access(open);
  EXPECT_EQ(open_access.AuthenticateRosAuth("10.0.0.3", observer, now).status, 403);
}

TEST(Access, ConnectionsPerAddressAreBounded) {
  Access::Options options = TokenOptions();
  options.max_connections_per_address = 2;
  Access access(options);
  EXPECT_TRUE(access.AdmitConnection("10.0.0.1"));
  EXPECT_TRUE(access.AdmitConnection("10.0.0.1"));
  EXPECT_FALSE(access.AdmitConnection("10.0.0.1"));
  EXPECT_TRUE(access.AdmitConnection("10.0.0.2"));
  access.ReleaseConnection("10.0.0.1");
  EXPECT_TRUE(access.AdmitConnection("10.0.0.1"));
}

TEST(ControlLease, OneHolderUntilReleaseOrTimeout) {
  ControlLease lease(std::chrono::milliseconds(5000));
  EXPECT_TRUE(lease.Acquire("ws:1", "operator ws:1", 0));
  EXPECT_FALSE(lease.Acquire("ws:2", "operator ws:2", kSecond));
  EXPECT_EQ(lease.HolderLabel(kSecond), "operator ws:1");
  EXPECT_TRUE(lease.Touch("ws:1", 4 * kSecond));             // heartbeat
  EXPECT_FALSE(lease.Acquire("ws:2", "b", 8 * kSecond));     // 4 s after the heartbeat: still held
  EXPECT_TRUE(lease.Acquire("ws:2", "b", 9 * kSecond + 1));  // lapsed 5 s after it
  EXPECT_FALSE(lease.Touch("ws:1", 9 * kSecond + 2));
  EXPECT_TRUE(lease.Release("ws:2", 10 * kSecond));
  EXPECT_FALSE(lease.HolderLabel(10 * kSecond).has_value());
}

TEST(ControlLease, TakeoverIsGrantedByTheHolderOrOnItsTimeout) {
  ControlLease lease(std::chrono::milliseconds(5000));
  ASSERT_TRUE(lease.Acquire("ws:1", "one", 0));
  EXPECT_FALSE(lease.RequestTakeover("ws:2", "two", kSecond));
  EXPECT_EQ(lease.State(kSecond, "ws:1")["takeover_requested_by"], "two");
  EXPECT_TRUE(lease.Grant("ws:1", 2 * kSecond));
  EXPECT_EQ(lease.HolderLabel(2 * kSecond), "two");
  EXPECT_TRUE(lease.State(2 * kSecond, "ws:2")["you"].get<bool>());

  EXPECT_FALSE(lease.RequestTakeover("ws:3", "three", 3 * kSecond));
  // The holder goes quiet: the one who asked gets it, not a third client arriving later.
  EXPECT_FALSE(lease.Acquire("ws:4", "four", 8 * kSecond));
  EXPECT_EQ(lease.HolderLabel(8 * kSecond), "three");
}

TEST(AuditLog, AppendsFlushedLinesRotatesBySizeAndTailsAcrossFiles) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("audit_test_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  const auto path = dir / "audit.jsonl";
  {
    AuditLog log(path, 400, 2);
    for (int i = 0; i < 12; ++i) log.Append({{"service", "clutch"}, {"n", i}});
    // Every line is on disk already (flushed), without closing the log.
    std::ifstream in(path);
    std::string line;
    ASSERT_TRUE(std::getline(in, line));
    const auto first = nlohmann::json::parse(line);
    EXPECT_TRUE(first.contains("stamp"));
    EXPECT_TRUE(first["stamp_ns"].is_number_integer());
    EXPECT_TRUE(std::filesystem::exists(dir / "audit.jsonl.1"));
    EXPECT_LE(std::filesystem::file_size(path), 400u);
    const auto tail = log.Tail(5);
    ASSERT_EQ(tail.size(), 5u);
    EXPECT_EQ(tail.back()["n"], 11);
    EXPECT_EQ(tail.front()["n"], 7);
  }
  EXPECT_THROW(AuditLog(dir / "audit.jsonl" / "not_a_dir" / "x.jsonl"), std::runtime_error);
  std::filesystem::remove_all(dir);
}

TEST(RestAuth, CookieValueFindsTheNamedCookieOnly) {
  EXPECT_EQ(CookieValue("a=1; bh4_session=abc; b=2", "bh4_session"), "abc");
  EXPECT_EQ(CookieValue("xbh4_session=abc", "bh4_session"), "");
  EXPECT_EQ(CookieValue("", "bh4_session"), "");
}

TEST(SecurityHeaders, PolicyAllowsOnlyThePagesOwnScriptsAndHost) {
  // sha256("alert(1)") in base64, as a browser computes it for the CSP.
  const auto hashes =
      InlineScriptHashes("<script>alert(1)</script><script src=\"/x.js\"></script>");
  ASSERT_EQ(hashes.size(), 1u);
  EXPECT_EQ(hashes[0], "'sha256-bhHHL3z2vDgxUt0W3dWQOrprscmda2Y5pLsLg4GF+pI='");
  const std::string policy = ContentSecurityPolicy("lab:8443", hashes);
  EXPECT_NE(policy.find("script-src 'self' 'sha256-"), std::string::npos);
  EXPECT_NE(policy.find("connect-src 'self' ws://lab:8443 wss://lab:8443"), std::string::npos);
  EXPECT_NE(policy.find("frame-ancestors 'none'"), std::string::npos);
  EXPECT_NE(policy.find("img-src 'self' blob: data:"), std::string::npos);
  EXPECT_EQ(ContentSecurityPolicy("evil; script-src *", {}).find("evil"), std::string::npos);
}

}  // namespace
}  // namespace teleop::server::net

// The pieces of network access control, without sockets: tokens and sessions, attempt
// limits, the control lease, the audit log, cookies and the page's security headers.
#include "server/net/access.h"

#include <gtest/gtest.h>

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

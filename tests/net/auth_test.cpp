#include "server/net/auth.h"

#include <set>

#include <gtest/gtest.h>

namespace teleop::server::net {
namespace {

TEST(Auth, GeneratedTokensAre32HexAndDiffer) {
  std::set<std::string> seen;
  for (int i = 0; i < 20; ++i) {
    const std::string token = GenerateToken();
    ASSERT_EQ(token.size(), 32u);
    EXPECT_EQ(token.find_first_not_of("0123456789abcdef"), std::string::npos);
    seen.insert(token);
  }
  EXPECT_EQ(seen.size(), 20u);
}

TEST(Auth, TokensEqualOnlyForTheSameToken) {
  EXPECT_TRUE(TokensEqual("abc123", "abc123"));
  EXPECT_FALSE(TokensEqual("abc124", "abc123"));
  EXPECT_FALSE(TokensEqual("abc12", "abc123"));
  EXPECT_FALSE(TokensEqual("abc1234", "abc123"));
  EXPECT_FALSE(TokensEqual("", "abc123"));
  EXPECT_FALSE(TokensEqual("", ""));  // no token configured: nothing matches
}

TEST(Auth, BearerTokenParsesTheScheme) {
  EXPECT_EQ(BearerToken("Bearer abc"), "abc");
  EXPECT_EQ(BearerToken("bearer   abc  "), "abc");
  EXPECT_EQ(BearerToken("Basic abc"), "");
  EXPECT_EQ(BearerToken("Bearer"), "");
  EXPECT_EQ(BearerToken(""), "");
}

TEST(Auth, QueryValueDecodesAndFindsTheKey) {
  EXPECT_EQ(QueryValue("token=abc&x=1", "token"), "abc");
  EXPECT_EQ(QueryValue("x=1&token=a%62c", "token"), "abc");
  EXPECT_EQ(QueryValue("tokenx=1", "token"), "");
  EXPECT_EQ(QueryValue("", "token"), "");
  EXPECT_EQ(QueryValue("token=%zz", "token"), "");
}

TEST(Auth, OriginAllowedForSameHostOrNoneOrListed) {
  EXPECT_TRUE(OriginAllowed("", "127.0.0.1:8080", {}));
  EXPECT_TRUE(OriginAllowed("http://127.0.0.1:8080", "127.0.0.1:8080", {}));
  EXPECT_FALSE(OriginAllowed("http://evil.example:8080", "127.0.0.1:8080", {}));
  EXPECT_FALSE(OriginAllowed("http://127.0.0.1:9999", "127.0.0.1:8080", {}));
  EXPECT_FALSE(OriginAllowed("null", "127.0.0.1:8080", {}));
  EXPECT_TRUE(OriginAllowed("http://ok.example", "127.0.0.1:8080", {"http://ok.example"}));
}

}  // namespace
}  // namespace teleop::server::net

#include "server/cli/args.h"

#include <gtest/gtest.h>

#include <stdexcept>

namespace teleop::server::cli {
namespace {

TEST(Args, ParsesValuesAndSwitches) {
  const Args args({"--port", "9000", "--json", "--bind=0.0.0.0"}, {"port", "bind"}, {"json"});
  EXPECT_EQ(args.GetInt("port", 0), 9000);
  EXPECT_EQ(args.Get("bind"), "0.0.0.0");
  EXPECT_TRUE(args.Has("json"));
  EXPECT_FALSE(args.Has("token"));
  EXPECT_EQ(args.Get("token", "x"), "x");
}

TEST(Args, RefusesBadInput) {
  EXPECT_THROW(Args({"--nope", "1"}, {"port"}), std::invalid_argument);
  EXPECT_THROW(Args({"--port"}, {"port"}), std::invalid_argument);
  EXPECT_THROW(Args({"stray"}, {"port"}), std::invalid_argument);
  EXPECT_THROW(Args({"--json=1"}, {}, {"json"}), std::invalid_argument);
  const Args args({"--port", "80x", "--square", "abc"}, {"port", "square"});
  EXPECT_THROW(args.GetInt("port", 0), std::invalid_argument);
  EXPECT_THROW(args.GetDouble("square", 0), std::invalid_argument);
  EXPECT_THROW(args.Require("missing"), std::invalid_argument);
}

}  // namespace
}  // namespace teleop::server::cli

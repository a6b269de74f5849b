#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "server/app/teleop_system.h"
#include "server/net/http_server.h"
#include "tests/support/http_client_test.h"
#include "tests/support/served_system_test.h"
#include "tests/support/wait.h"

namespace teleop::server {
namespace {

namespace fs = std::filesystem;

constexpr const char* kToken = "0123456789abcdef0123456789abcdef";

/// Runs `promtool check metrics` (Debian's prometheus package) on `text`; its exit status
/// and what it printed.
std::pair<int, std::string> Promtool(const std::string& text) {
  const fs::path file =
      fs::temp_directory_path() / ("teleop_metrics_" + std::to_string(::getpid()));
  std::ofstream(file) << text;
  const std::string command = "promtool check metrics < " + file.string() + " 2>&1";
  FILE* pipe = ::popen(command.c_str(), "r");
  std::string output;
  char chunk[512];
  while (pipe != nullptr && std::fgets(chunk, sizeof chunk, pipe) != nullptr) output += chunk;
  const int status = pipe != nullptr ? ::pclose(pipe) : -1;
  fs::remove(file);
  return {status, output};
}

TEST(Metrics, LiveMetricsPassPromtoolWithCountersAndStageLatencies) {
  ASSERT_EQ(std::system("command -v promtool > /dev/null"), 0)
      << "promtool missing: scripts/setup installs Debian's prometheus package";
  const fs::path tmp =
      fs::temp_directory_path() / ("teleop_metrics_dir_" + std::to_string(::getpid()));
  fs::create_directories(tmp);
  app::SystemOptions options;
  options.source = "synthetic:idle";
  options.calibration_path = (tmp / "stereo.yml").string();
  testing::ServedSystem served(options, kToken);
  const unsigned short port = served.server().port();
  // Two WebSocket clients come and go: no per-connection label may remain.
  for (int i = 0; i < 2; ++i) {
    testing::WsClient client(port, "/ws");
    ASSERT_TRUE(client.ReadOp("hello"));
  }
  std::string text;
  ASSERT_TRUE(testing::WaitFor([&] {
    text = testing::Request(port, testing::http::verb::get, "/metrics").body;
    return text.find("teleop_truth_error_meters_bucket{le=\"+Inf\"} ") != std::string::npos &&
           text.find("teleop_truth_error_meters_count 0\n") == std::string::npos;
  })) << text;
  const auto [status, output] = Promtool(text);
  EXPECT_EQ(status, 0) << output;
  EXPECT_EQ(output, "") << output;  // no lint findings either
  EXPECT_NE(text.find("# TYPE teleop_frames_total counter\n"), std::string::npos);
  EXPECT_NE(text.find("# TYPE teleop_vision_errors_total counter\n"), std::string::npos);
  EXPECT_NE(text.find("# TYPE teleop_stage_latency_seconds histogram\n"), std::string::npos);
  EXPECT_NE(text.find("teleop_stage_latency_seconds_bucket{stage=\"detect\",le=\"0.001\"} "),
            std::string::npos);
  EXPECT_NE(text.find("teleop_stage_latency_seconds_count{stage=\"detect\"} "), std::string::npos);
  EXPECT_NE(text.find("# TYPE teleop_truth_error_meters histogram\n"), std::string::npos);
  EXPECT_EQ(text.find("# TYPE teleop_frames gauge"), std::string::npos);
  EXPECT_EQ(text.find("client=\""), std::string::npos);
  fs::remove_all(tmp);
}

}  // namespace
}  // namespace teleop::server

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <regex>
#include <string>
#include <thread>

#include <gtest/gtest.h>

#include "tests/support/http_client_test.h"

extern char** environ;

namespace teleop::server::cli {
namespace {

/// Runs `bh4-teleop serve ARGS`, reads its stdout until the operator URL shows up.
struct ServeProcess {
  explicit ServeProcess(std::vector<std::string> args) {
    int fds[2];
    EXPECT_EQ(pipe(fds), 0);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_adddup2(&actions, fds[1], STDOUT_FILENO);
    posix_spawn_file_actions_addclose(&actions, fds[0]);
    args.insert(args.begin(), {TELEOP_BINARY, "serve"});
    std::vector<char*> argv;
    for (auto& arg : args) argv.push_back(arg.data());
    argv.push_back(nullptr);
    EXPECT_EQ(posix_spawn(&pid, TELEOP_BINARY, &actions, nullptr, argv.data(), environ), 0);
    posix_spawn_file_actions_destroy(&actions);
    close(fds[1]);
    out_fd = fds[0];
    fcntl(out_fd, F_SETFL, O_NONBLOCK);
  }
  ~ServeProcess() {
    if (pid > 0) {
      kill(pid, SIGKILL);
      waitpid(pid, nullptr, 0);
    }
    close(out_fd);
  }
  /// Reads stdout until `pattern` matches or 20 s pass.
  bool WaitFor(const std::regex& pattern, std::smatch& match) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    while (std::chrono::steady_clock::now() < end) {
      char buffer[4096];
      const ssize_t n = read(out_fd, buffer, sizeof buffer);
      if (n > 0) output.append(buffer, static_cast<size_t>(n));
      if (std::regex_search(output, match, pattern)) return true;
      if (n <= 0) std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return false;
  }
  /// Sends `signal` and returns the exit status (or -1 if it did not exit in 10 s).
  int Stop(int signal) {
    kill(pid, signal);
    for (int i = 0; i < 500; ++i) {
      int status = 0;
      if (waitpid(pid, &status, WNOHANG) == pid) {
        pid = -1;
        return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return -1;
  }
  pid_t pid = -1;
  int out_fd = -1;
  std::string output;
};

TEST(SystemCli, ServePrintsBothUrlsOnAnEphemeralPortAndStopsOnSigterm) {
  ServeProcess serve({"--port", "0", "--source", "synthetic:idle"});
  std::smatch match;
  ASSERT_TRUE(serve.WaitFor(std::regex(R"(operator: http://127\.0\.0\.1:(\d+)/\?token=([0-9a-f]{32}))"), match))
      << serve.output;
  const int port = std::stoi(match[1]);
  const std::string token = match[2];
  EXPECT_NE(port, 0);
  EXPECT_NE(serve.output.find("observer: http://127.0.0.1:" + std::to_string(port) + "/\n"), std::string::npos);
  const auto healthz = testing::Request(static_cast<unsigned short>(port), testing::http::verb::get, "/healthz");
  EXPECT_EQ(healthz.status, 200);
  const auto estop = testing::Request(static_cast<unsigned short>(port), testing::http::verb::post, "/api/v1/estop",
                                      "", {{"Authorization", "Bearer " + token}});
  EXPECT_EQ(estop.status, 200);
  EXPECT_EQ(serve.Stop(SIGTERM), 0);
}

TEST(SystemCli, ServeWithATokenStopsOnSigint) {
  ServeProcess serve({"--port", "0", "--token", "mytoken", "--source", "synthetic:idle"});
  std::smatch match;
  ASSERT_TRUE(serve.WaitFor(std::regex(R"(\?token=mytoken)"), match)) << serve.output;
  EXPECT_EQ(serve.Stop(SIGINT), 0);
}

TEST(SystemCli, ServeRefusesBadArguments) {
  ServeProcess serve({"--port", "99999"});
  EXPECT_NE(serve.Stop(0), 0);
}

}  // namespace
}  // namespace teleop::server::cli

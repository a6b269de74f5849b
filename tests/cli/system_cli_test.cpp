#include <fcntl.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <filesystem>
#include <regex>
#include <string>

#include "tests/support/http_client_test.h"
#include "tests/support/wait.h"

extern char** environ;

namespace teleop::server::cli {
namespace {

/// Runs `bh4-teleop serve ARGS` (or another `command`), reads its stdout and stderr.
struct ServeProcess {
  explicit ServeProcess(std::vector<std::string> args,
                        const std::vector<std::string>& command = {"serve"}) {
    int fds[2];
    EXPECT_EQ(pipe(fds), 0);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_adddup2(&actions, fds[1], STDOUT_FILENO);
    posix_spawn_file_actions_adddup2(&actions, fds[1], STDERR_FILENO);
    posix_spawn_file_actions_addclose(&actions, fds[0]);
    args.insert(args.begin(), command.begin(), command.end());
    args.insert(args.begin(), TELEOP_BINARY);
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
  /// Reads stdout as it comes until `pattern` matches; false if stdout closes first or
  /// 20 s pass.
  bool WaitForOutput(const std::regex& pattern, std::smatch& match) {
    using Clock = std::chrono::steady_clock;
    const auto end = Clock::now() + std::chrono::seconds(20);
    while (!std::regex_search(output, match, pattern)) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(end - Clock::now());
      if (left.count() <= 0) return false;
      pollfd readable{out_fd, POLLIN, 0};
      const int ready = poll(&readable, 1, static_cast<int>(left.count()));
      if (ready < 0 && errno == EINTR) continue;
      if (ready <= 0) return false;
      char buffer[4096];
      const ssize_t n = read(out_fd, buffer, sizeof buffer);
      if (n == 0) return false;  // the process closed its stdout
      if (n > 0) output.append(buffer, static_cast<size_t>(n));
    }
    return true;
  }
  /// Reads the output to its end and returns the exit status (-1 after 20 s).
  int Wait() {
    std::smatch ignored;
    WaitForOutput(std::regex("(?!)"), ignored);  // until stdout closes (or 20 s)
    int status = 0;
    if (!testing::WaitFor([&] { return waitpid(pid, &status, WNOHANG) == pid; })) return -1;
    pid = -1;
    return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  }
  /// Sends `signal` and returns the exit status (or -1 if it did not exit in 10 s).
  int Stop(int signal) {
    kill(pid, signal);
    int status = 0;
    if (!testing::WaitFor([&] { return waitpid(pid, &status, WNOHANG) == pid; })) return -1;
    pid = -1;
    return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  }
  pid_t pid = -1;
  int out_fd = -1;
  std::string output;
};

TEST(SystemCli, ServePrintsBothUrlsOnAnEphemeralPortAndStopsOnSigterm) {
  ServeProcess serve({"--port", "0", "--source", "synthetic:idle"});
  std::smatch match;
  ASSERT_TRUE(serve.WaitForOutput(
      std::regex(R"(operator: http://127\.0\.0\.1:(\d+)/#token=([0-9a-f]{32}))"), match))
      << serve.output;
  const int port = std::stoi(match[1]);
  const std::string token = match[2];
  EXPECT_NE(port, 0);
  EXPECT_NE(serve.output.find("observer: http://127.0.0.1:" + std::to_string(port) + "/\n"),
            std::string::npos);
  const auto healthz =
      testing::Request(static_cast<unsigned short>(port), testing::http::verb::get, "/healthz");
  EXPECT_EQ(healthz.status, 200);
  const auto estop = testing::Request(static_cast<unsigned short>(port), testing::http::verb::post,
                                      "/api/v1/estop", "", {{"Authorization", "Bearer " + token}});
  EXPECT_EQ(estop.status, 200);
  EXPECT_EQ(serve.Stop(SIGTERM), 0);
}

TEST(SystemCli, ServeRefusesToBindBeyondLoopbackWithoutTlsUnlessAllowed) {
  ServeProcess refused({"--port", "0", "--bind", "0.0.0.0", "--source", "synthetic:idle"});
  EXPECT_EQ(refused.Wait(), 1);
  EXPECT_NE(refused.output.find("--tls-cert"), std::string::npos) << refused.output;
  ServeProcess allowed(
      {"--port", "0", "--bind", "0.0.0.0", "--allow-plaintext", "--source", "synthetic:idle"});
  std::smatch match;
  ASSERT_TRUE(allowed.WaitForOutput(std::regex(R"(WARNING: serving plain HTTP)"), match))
      << allowed.output;
  EXPECT_EQ(allowed.Stop(SIGTERM), 0);
}

TEST(SystemCli, CertMakesAPairThatServeUsesForHttps) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("bh4_cert_cli_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  ServeProcess cert({"--output", dir.string(), "--host", "localhost", "--host", "127.0.0.1"},
                    {"cert"});
  EXPECT_EQ(cert.Wait(), 0) << cert.output;
  EXPECT_TRUE(std::filesystem::exists(dir / "cert.pem"));
  EXPECT_EQ(std::filesystem::status(dir / "key.pem").permissions() &
                (std::filesystem::perms::group_all | std::filesystem::perms::others_all),
            std::filesystem::perms::none);
  ServeProcess serve({"--port", "0", "--source", "synthetic:idle", "--tls-cert",
                      (dir / "cert.pem").string(), "--tls-key", (dir / "key.pem").string()});
  std::smatch match;
  ASSERT_TRUE(
      serve.WaitForOutput(std::regex(R"(operator: https://127\.0\.0\.1:(\d+)/#token=)"), match))
      << serve.output;
  EXPECT_EQ(serve.Stop(SIGTERM), 0);
  std::filesystem::remove_all(dir);
}

TEST(SystemCli, ServeWithATokenStopsOnSigint) {
  ServeProcess serve({"--port", "0", "--token", "mytoken", "--source", "synthetic:idle"});
  std::smatch match;
  ASSERT_TRUE(serve.WaitForOutput(std::regex(R"(#token=mytoken)"), match)) << serve.output;
  EXPECT_EQ(serve.Stop(SIGINT), 0);
}

TEST(SystemCli, ServeRefusesBadArguments) {
  ServeProcess serve({"--port", "99999"});
  EXPECT_NE(serve.Stop(0), 0);
}

}  // namespace
}  // namespace teleop::server::cli

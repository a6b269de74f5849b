// Long commands show progress on a terminal's stderr and nothing when stderr is a pipe or a
// file. The terminal is util-linux `script` (a pseudo-terminal for stdin, stdout, stderr).
#include <gtest/gtest.h>

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

namespace {

namespace fs = std::filesystem;

std::string Slurp(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

class ProgressCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::path(::testing::TempDir()) / ("progress_cli_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    if (std::system("command -v script >/dev/null 2>&1") != 0) GTEST_SKIP() << "util-linux script is not installed";
  }
  void TearDown() override { fs::remove_all(dir_); }

  /// Runs bh4-teleop `words` with stdout and stderr on a pseudo-terminal; returns what it showed.
  std::string OnTerminal(const std::string& words) {
    const fs::path shown = dir_ / "terminal.txt";
    const std::string cmd = "script -qec \"" + std::string(TELEOP_BINARY) + " " + words + "\" /dev/null > " +
                            shown.string() + " 2>&1 < /dev/null";
    EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
    return Slurp(shown);
  }

  /// Runs bh4-teleop `words` with stderr into a file; returns that stderr.
  std::string Piped(const std::string& words) {
    const fs::path err = dir_ / "stderr.txt";
    const std::string cmd = std::string(TELEOP_BINARY) + " " + words + " > /dev/null 2> " + err.string();
    EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
    return Slurp(err);
  }

  fs::path dir_;
};

TEST_F(ProgressCli, RenderShowsProgressOnATerminalOnly) {
  const std::string shown = OnTerminal("render --scenario idle --frames 3 --size 320x240 --output " +
                                       (dir_ / "a").string());
  EXPECT_NE(shown.find("\rrender: 1/23 pairs (4.3%)"), std::string::npos) << shown;
  EXPECT_NE(shown.find("render: 23/23 pairs (100.0%), took "), std::string::npos) << shown;
  const std::string piped = Piped("render --scenario idle --frames 3 --size 320x240 --output " + (dir_ / "b").string());
  EXPECT_EQ(piped.find('\r'), std::string::npos) << piped;
  EXPECT_EQ(piped.find("pairs ("), std::string::npos) << piped;
}

TEST_F(ProgressCli, TrackShowsProgressWhenItsLinesGoToAFile) {
  const std::string source = " --source synthetic:idle@320x240 ";
  const std::string to_file = OnTerminal("track" + source + "--output " + (dir_ / "t.jsonl").string());
  EXPECT_NE(to_file.find("\rtrack: 1/90 frames (1.1%)"), std::string::npos) << to_file;
  EXPECT_NE(to_file.find("track: 90/90 frames (100.0%), took "), std::string::npos) << to_file;
  EXPECT_NE(to_file.find("track: 90 frames, detection"), std::string::npos) << to_file;  // the summary follows
  // The JSON lines on the terminal itself: no progress line between them.
  const std::string to_terminal = OnTerminal("track" + source);
  EXPECT_NE(to_terminal.find("\"joint_state\""), std::string::npos) << to_terminal.substr(0, 400);
  EXPECT_EQ(to_terminal.find("frames ("), std::string::npos);
  const std::string piped = Piped("track" + source + "--output " + (dir_ / "p.jsonl").string());
  EXPECT_EQ(piped.find('\r'), std::string::npos) << piped;
  EXPECT_EQ(piped.find("frames ("), std::string::npos) << piped;
}

}  // namespace

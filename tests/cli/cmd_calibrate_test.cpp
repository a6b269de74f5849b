#include <gtest/gtest.h>
#include <stdlib.h>
#include <sys/wait.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <vector>

#include "vision/stereo_calibration.h"

namespace teleop::server::cli {
namespace {

namespace fs = std::filesystem;

constexpr const char* kDocData = "/usr/share/doc/opencv-doc/examples/data";

struct CliRun {
  int exit_code = -1;
  std::string output;  ///< stdout and stderr
};

/// Runs `bh4-teleop calibrate <arguments>` and captures its output.
CliRun Calibrate(const std::string& arguments) {
  const std::string command = std::string(TELEOP_BINARY) + " calibrate " + arguments + " 2>&1";
  CliRun run;
  FILE* pipe = ::popen(command.c_str(), "r");
  if (pipe == nullptr) return run;
  std::array<char, 4096> buffer{};
  size_t n = 0;
  while ((n = std::fread(buffer.data(), 1, buffer.size(), pipe)) > 0)
    run.output.append(buffer.data(), n);
  const int status = ::pclose(pipe);
  run.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return run;
}

std::string Quote(const std::string& s) { return "'" + s + "'"; }

class CalibrateCli : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(fs::is_directory(kDocData))
        << kDocData << " is missing: install opencv-doc (scripts/setup)";
    std::string pattern = (fs::temp_directory_path() / "calib_cli_XXXXXX").string();
    ASSERT_NE(::mkdtemp(pattern.data()), nullptr);
    dir_ = pattern;
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string Path(const std::string& name) const { return (dir_ / name).string(); }
  static std::string Doc(const std::string& name) {
    return Quote(std::string(kDocData) + "/" + name);
  }

  fs::path dir_;
};

TEST_F(CalibrateCli, CalibratesTheOpenCvDocPairs) {
  const std::string out = Path("rig.yml");
  // left[01]*.jpg: the 13 numbered pairs, not the unnumbered left.jpg.
  const CliRun run =
      Calibrate("--left " + Doc("left[01]*.jpg") + " --right " + Doc("right[01]*.jpg") +
                " --board 9x6 --square 0.025 --output " + Quote(out));
  ASSERT_EQ(run.exit_code, 0) << run.output;
  EXPECT_NE(run.output.find("pairs used: 13"), std::string::npos) << run.output;
  EXPECT_NE(run.output.find("pairs skipped: 0"), std::string::npos) << run.output;
  EXPECT_NE(run.output.find("RMS reprojection error"), std::string::npos) << run.output;
  EXPECT_NE(run.output.find("baseline"), std::string::npos) << run.output;
  // The report: a distortion model per camera chosen by held-out error, std devs, the
  // predicted 3D error at the default working distance.
  EXPECT_NE(run.output.find("left camera: distortion model k1,k2"), std::string::npos)
      << run.output;
  EXPECT_NE(run.output.find("right camera: distortion model k1,k2"), std::string::npos)
      << run.output;
  EXPECT_NE(run.output.find("(held-out RMS px: none "), std::string::npos) << run.output;
  EXPECT_NE(run.output.find("fx 5"), std::string::npos) << run.output;
  EXPECT_NE(run.output.find(" +- "), std::string::npos) << run.output;
  EXPECT_NE(run.output.find("predicted 3D error at 0.50 m"), std::string::npos) << run.output;
  const vision::StereoCalibration c = vision::LoadCalibration(out);
  EXPECT_EQ(c.pairs_used, 13);
  EXPECT_LE(c.rms, 0.5);
  EXPECT_LE(c.epipolar_error, 0.2);
  EXPECT_NEAR(c.BaselineM(), 0.083, 0.005);
}

TEST_F(CalibrateCli, ReportsSkippedPairsAndWhy) {
  // Five good pairs (defaults 9x6 / 0.025), one unreadable and one without a board.
  for (const std::string id : {"01", "02", "03", "04", "05"}) {
    fs::copy_file(std::string(kDocData) + "/left" + id + ".jpg", Path("l" + id + ".jpg"));
    fs::copy_file(std::string(kDocData) + "/right" + id + ".jpg", Path("r" + id + ".jpg"));
  }
  std::ofstream(Path("l06.jpg")) << "not a jpeg";
  fs::copy_file(std::string(kDocData) + "/right06.jpg", Path("r06.jpg"));
  fs::copy_file(std::string(kDocData) + "/left07.jpg", Path("l07.jpg"));
  ASSERT_TRUE(cv::imwrite(Path("r07.jpg"), cv::Mat(480, 640, CV_8UC1, cv::Scalar(128))));
  const CliRun run = Calibrate("--left " + Quote(Path("l*.jpg")) + " --right " +
                               Quote(Path("r*.jpg")) + " --output " + Quote(Path("rig.xml")));
  ASSERT_EQ(run.exit_code, 0) << run.output;
  EXPECT_NE(run.output.find("pairs used: 5"), std::string::npos) << run.output;
  EXPECT_NE(run.output.find("pairs skipped: 2"), std::string::npos) << run.output;
  EXPECT_NE(run.output.find("l06.jpg + r06.jpg: unreadable image"), std::string::npos)
      << run.output;
  EXPECT_NE(run.output.find("l07.jpg + r07.jpg: board not found in the right image"),
            std::string::npos)
      << run.output;
  EXPECT_TRUE(fs::exists(Path("rig.xml")));
}

TEST_F(CalibrateCli, TooFewPairsWritesNothing) {
  const std::string out = Path("rig.yml");
  const CliRun run = Calibrate("--left " + Doc("left0[1-3].jpg") + " --right " +
                               Doc("right0[1-3].jpg") + " --output " + Quote(out));
  EXPECT_NE(run.exit_code, 0);
  EXPECT_NE(run.output.find("too few usable board pairs: 3"), std::string::npos) << run.output;
  EXPECT_FALSE(fs::exists(out));
  const CliRun none = Calibrate("--left " + Doc("left[01]*.jpg") + " --right " +
                                Doc("right[01]*.jpg") + " --board 7x7 --output " + Quote(out));
  EXPECT_NE(none.exit_code, 0);
  EXPECT_NE(none.output.find("pairs used: 0"), std::string::npos) << none.output;
  EXPECT_NE(none.output.find("board not found"), std::string::npos) << none.output;
  EXPECT_FALSE(fs::exists(out));
}

TEST_F(CalibrateCli, RefusesBadArguments) {
  const std::string out = Quote(Path("rig.yml"));
  const std::string pairs = "--left " + Doc("left0*.jpg") + " --right " + Doc("right0*.jpg");
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"", "--left"},
      {"--left " + Doc("left0*.jpg") + " --output " + out, "--right"},
      {pairs, "--output"},
      {pairs + " --board 9by6 --output " + out, "--board"},
      {pairs + " --board 1x6 --output " + out, "--board"},
      {pairs + " --square -0.02 --output " + out, "--square"},
      {pairs + " --square abc --output " + out, "--square"},
      {pairs + " --distance 0 --output " + out, "--distance"},
      {pairs + " --output " + Quote(Path("rig.txt")), "--output"},
      {pairs + " --output " + Quote(Path("missing/rig.yml")), "does not exist"},
      {pairs + " --bogus 1 --output " + out, "--bogus"},
      {"--left " + Doc("left0*.jpg") + " --right " + Doc("right[01]*.jpg") + " --output " + out,
       "counts"},
      {"--left " + Quote(Path("none*.png")) + " --right " + Doc("right0*.jpg") + " --output " + out,
       "no files match"},
  };
  for (const auto& [arguments, expected] : cases) {
    SCOPED_TRACE(arguments);
    const CliRun run = Calibrate(arguments);
    EXPECT_NE(run.exit_code, 0);
    EXPECT_NE(run.output.find(expected), std::string::npos) << run.output;
    EXPECT_EQ(std::count(run.output.begin(), run.output.end(), '\n'), 1) << run.output;
    EXPECT_FALSE(fs::exists(Path("rig.yml")));
  }
}

}  // namespace
}  // namespace teleop::server::cli

// Regression tests for inputs found by the libFuzzer targets of tests/fuzz (issue 7):
// each feeds a crashing input through the same function and expects a clear error.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>

#include "vision/stereo_calibration.h"

namespace teleop::vision {
namespace {

const std::string kLengthErrorFile = TELEOP_TEST_DATA_DIR "/fuzz/calibration_length_error.yml";

std::string ReadAll(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

// calibration_fuzz: a corrupt YAML file made OpenCV's FileStorage throw std::length_error,
// which escaped LoadCalibration (documented to throw std::runtime_error) and terminated.
TEST(CalibrationFuzzRegression, CorruptFileThatMadeOpenCvThrowLengthErrorIsRefused) {
  try {
    LoadCalibration(kLengthErrorFile);
    FAIL() << "the corrupt calibration loaded";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(kLengthErrorFile), std::string::npos) << e.what();
  }
}

TEST(CalibrationFuzzRegression, SameTextFromStringIsRefused) {
  const std::string text = ReadAll(kLengthErrorFile);
  ASSERT_FALSE(text.empty());
  try {
    LoadCalibrationFromString(text, "fuzz input");
    FAIL() << "the corrupt calibration loaded";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("fuzz input"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace teleop::vision

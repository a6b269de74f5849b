// Regression tests for inputs found by the libFuzzer targets of tests/fuzz (issue 7):
// each feeds a crashing input through the same function and expects a clear error.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <stdexcept>
#include <string>

#include "vision/image_folder_source.h"
#include "vision/stereo_calibration.h"
#include "vision/synthetic_source.h"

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

// calibration_fuzz: XML that ends (or stops at a NUL byte) right after an attribute's '='
// made OpenCV 4.6's FileStorage read through a null pointer: a REST calibration upload of
// "<?xml version=" crashed the server. Refused before OpenCV sees it.
TEST(CalibrationFuzzRegression, XmlEndingAfterAttributeEqualsIsRefused) {
  const std::string found =
      ReadAll(TELEOP_TEST_DATA_DIR "/fuzz/calibration_xml_truncated_attribute.xml");
  ASSERT_FALSE(found.empty());
  for (const std::string& text :
       {found, std::string("<?xml version="), std::string("<?xml a=\"1\" v="),
        std::string("<?xml version=\"1.0\"?><opencv_storage><a b=")}) {
    EXPECT_THROW(LoadCalibrationFromString(text, "upload"), std::runtime_error) << text;
  }
  const std::string path = testing::TempDir() + "/fuzz_truncated.xml";
  std::ofstream(path, std::ios::binary) << "<?xml version=";
  try {
    LoadCalibration(path);
    FAIL() << "the truncated XML loaded";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
}

// calibration_fuzz: a lone CR inside a tag ("<?xml vzersion=\r\r...") made OpenCV 4.6's XML
// parser look for a next line that is not there and read through a null pointer; so did
// XML cut off inside a tag after whitespace. Refused (or parsed as line ends) instead.
TEST(CalibrationFuzzRegression, LoneCarriageReturnsAndTagsCutOffAreRefused) {
  const std::string found = ReadAll(TELEOP_TEST_DATA_DIR "/fuzz/calibration_xml_lone_cr.xml");
  ASSERT_FALSE(found.empty());
  for (const std::string& text :
       {found, std::string("<?xml version=\r"), std::string("<?xml version=  \n "),
        std::string("<?xml version=\r\r x\">"), std::string("<opencv_storage attr"),
        std::string("<?xml version=\"1.0\"?>\r<opencv_storage>\r<M1 type_id=\r")}) {
    EXPECT_THROW(LoadCalibrationFromString(text, "upload"), std::runtime_error) << text;
    const std::string path = testing::TempDir() + "/fuzz_lone_cr.xml";
    std::ofstream(path, std::ios::binary | std::ios::trunc) << text;
    EXPECT_THROW(LoadCalibration(path), std::runtime_error) << text;
  }
}

// The line-end normalization keeps good files good: a calibration saved with CR LF (or
// old Mac CR) line ends loads the same, from a file and from text.
TEST(CalibrationFuzzRegression, CrLfCalibrationsStillLoad) {
  const StereoCalibration calibration =
      *SyntheticSource("idle", false, {640, 480}).known_calibration();
  for (const std::string ext : {".yml", ".xml"}) {
    const std::string path = testing::TempDir() + "/crlf_calibration" + ext;
    SaveCalibration(calibration, path);
    const std::string unix_text = ReadAll(path);
    for (const std::string ending : {"\r\n", "\r"}) {
      std::string text;
      for (const char c : unix_text) text += c == '\n' ? ending : std::string(1, c);
      const StereoCalibration loaded = LoadCalibrationFromString(text, "crlf");
      EXPECT_EQ(loaded.image_size, calibration.image_size) << ext;
      EXPECT_LT(cv::norm(loaded.T, calibration.T, cv::NORM_INF), 1e-12) << ext;
      std::ofstream(path, std::ios::binary | std::ios::trunc) << text;
      EXPECT_LT(cv::norm(LoadCalibration(path).M1, calibration.M1, cv::NORM_INF), 1e-12) << ext;
    }
  }
}

// image_folder_fuzz: a frames.jsonl "frame" (or "stamp_ns") too large for int64, like
// 3.3e95, was converted with get<int64_t>(): undefined behaviour (UBSan). Refused by name.
TEST(ImageFolderFuzzRegression, HugeFrameNumbersAreRefusedNamingTheLine) {
  const std::filesystem::path dir = std::filesystem::path(testing::TempDir()) / "fuzz_huge_frame";
  std::filesystem::remove_all(dir);
  for (const char* side : {"left", "right"}) {
    std::filesystem::create_directories(dir / side);
    cv::imwrite((dir / side / "000000.png").string(), cv::Mat(12, 16, CV_8UC1, cv::Scalar(200)));
  }
  for (const std::string& line : {std::string(R"({"frame":3.33e95,"stamp_ns":0})"),
                                  std::string(R"({"frame":0,"stamp_ns":1e300})"),
                                  std::string(R"({"frame":"0","stamp_ns":0})")}) {
    std::ofstream(dir / "frames.jsonl", std::ios::trunc) << line << "\n";
    try {
      ImageFolderSource source(dir.string(), false);
      ADD_FAILURE() << "accepted " << line;
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find("frames.jsonl line 1"), std::string::npos) << e.what();
    }
  }
  std::filesystem::remove_all(dir);
}

// image_folder_fuzz: a stamp_ns of INT64_MIN made the fps span and the loop offset overflow
// (signed overflow, UBSan), and so did the 30 fps stamp of a 17-digit frame name. Stamps
// must be in [0, kMaxStampNs]; a frame number too large for a stamp needs its stamp_ns.
TEST(ImageFolderFuzzRegression, StampsOutOfRangeAreRefusedAndLoopsCannotOverflow) {
  const std::filesystem::path dir = std::filesystem::path(testing::TempDir()) / "fuzz_stamps";
  std::filesystem::remove_all(dir);
  const auto write_pair = [&](const std::string& name) {
    for (const char* side : {"left", "right"}) {
      std::filesystem::create_directories(dir / side);
      cv::imwrite((dir / side / name).string(), cv::Mat(12, 16, CV_8UC1, cv::Scalar(200)));
    }
  };
  write_pair("000000.png");
  write_pair("000001.png");
  for (const std::string& stamp : {std::string("-9223372036854775808"), std::string("-1"),
                                   std::to_string(ImageFolderSource::kMaxStampNs + 1)}) {
    std::ofstream(dir / "frames.jsonl", std::ios::trunc)
        << R"({"frame":0,"stamp_ns":0})"
        << "\n"
        << R"({"frame":1,"stamp_ns":)" << stamp << "}\n";
    try {
      ImageFolderSource source(dir.string(), true);
      ADD_FAILURE() << "accepted stamp_ns " << stamp;
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find("frames.jsonl line 2"), std::string::npos) << e.what();
    }
  }
  // The largest stamps allowed: looping ends with an error once the offset would overflow.
  std::ofstream(dir / "frames.jsonl", std::ios::trunc)
      << R"({"frame":0,"stamp_ns":0})"
      << "\n"
      << R"({"frame":1,"stamp_ns":)" << ImageFolderSource::kMaxStampNs << "}\n";
  ImageFolderSource looping(dir.string(), true);
  StereoFrame frame;
  int64_t last = -1;
  int frames = 0;
  while (looping.Next(frame) == FrameStatus::kFrame && frames < 100) {
    EXPECT_GT(frame.stamp_ns, last);
    last = frame.stamp_ns;
    ++frames;
  }
  EXPECT_LT(frames, 100);
  EXPECT_NE(looping.last_error().find("overflow"), std::string::npos) << looping.last_error();
  // A 17-digit frame number has no 30 fps stamp in int64: refused unless frames.jsonl gives one.
  std::filesystem::remove_all(dir);
  write_pair("11111111111111111.png");
  try {
    ImageFolderSource source(dir.string(), false);
    ADD_FAILURE() << "accepted a frame number too large for a stamp";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("too large"), std::string::npos) << e.what();
  }
  std::ofstream(dir / "frames.jsonl") << R"({"frame":11111111111111111,"stamp_ns":5})"
                                      << "\n";
  ImageFolderSource stamped(dir.string(), false);
  ASSERT_EQ(stamped.Next(frame), FrameStatus::kFrame);
  EXPECT_EQ(frame.stamp_ns, 5);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace teleop::vision

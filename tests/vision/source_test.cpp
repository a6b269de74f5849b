#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>
#include <stdexcept>

#include "vision/image_folder_source.h"
#include "vision/stereo_calibration.h"
#include "vision/stereo_frame.h"
#include "vision/synthetic_source.h"
#include "vision/video_source.h"

namespace teleop::vision {
namespace {

namespace fs = std::filesystem;

/// A fresh temporary folder per test, removed afterwards.
class SourceFolder : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("teleop_source_" + std::string(info->name()) + "_" + std::to_string(getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_ / "left");
    fs::create_directories(dir_ / "right");
  }
  void TearDown() override { fs::remove_all(dir_); }

  /// Writes `count` small synthetic pairs named 000000.png ... and returns them.
  std::vector<StereoFrame> WritePairs(int count, cv::Size size = {320, 240}) {
    SyntheticSource source("idle", false, size);
    std::vector<StereoFrame> frames(count);
    for (int i = 0; i < count; ++i) {
      source.Render(i, frames[i]);
      char name[32];
      std::snprintf(name, sizeof(name), "%06d.png", i);
      cv::imwrite((dir_ / "left" / name).string(), frames[i].left);
      cv::imwrite((dir_ / "right" / name).string(), frames[i].right);
    }
    return frames;
  }

  std::string ErrorOf(const std::string& spec) {
    try {
      OpenSource(spec, false);
    } catch (const std::exception& e) {
      return e.what();
    }
    return "";
  }

  fs::path dir_;
};

TEST_F(SourceFolder, ImagesRoundTrip) {
  const std::vector<StereoFrame> written = WritePairs(3);
  {
    std::ofstream truth(dir_ / "truth.jsonl");
    truth << R"({"frame":1,"fingertips":{"index":[0.01,0.02,0.5],"thumb":[-0.01,0.03,0.51]}})"
          << "\n";
    std::ofstream stamps(dir_ / "frames.jsonl");
    for (int i = 0; i < 3; ++i)
      stamps << "{\"frame\":" << i << ",\"stamp_ns\":" << (1000 + 50000000LL * i) << "}\n";
  }
  auto source = OpenSource("images:" + dir_.string(), false);
  EXPECT_EQ(source->Describe(), "images:" + dir_.string());
  EXPECT_NEAR(source->fps(), 20.0, 1e-9);
  EXPECT_EQ(source->frame_count(), 3);
  StereoFrame frame;
  for (int i = 0; i < 3; ++i) {
    ASSERT_EQ(source->Next(frame), FrameStatus::kFrame) << source->last_error();
    EXPECT_EQ(frame.index, i);
    EXPECT_EQ(frame.stamp_ns, 1000 + 50000000LL * i);
    EXPECT_EQ(cv::norm(frame.left, written[i].left, cv::NORM_INF), 0.0);
    EXPECT_EQ(cv::norm(frame.right, written[i].right, cv::NORM_INF), 0.0);
    EXPECT_EQ(frame.truth.has_value(), i == 1);
  }
  EXPECT_EQ(source->Next(frame), FrameStatus::kEnd);
}

TEST_F(SourceFolder, ImagesLoopKeepsCounting) {
  WritePairs(2);
  ImageFolderSource source(dir_.string(), true);
  EXPECT_EQ(source.frame_count(), -1);  // endless
  StereoFrame frame;
  for (int i = 0; i < 5; ++i) ASSERT_EQ(source.Next(frame), FrameStatus::kFrame);
  EXPECT_EQ(frame.index, 4);
  EXPECT_GT(frame.stamp_ns, 0);
  EXPECT_FALSE(frame.truth.has_value());
}

TEST_F(SourceFolder, RefusesMissingAndEmptyFolders) {
  EXPECT_NE(ErrorOf("images:" + (dir_ / "nope").string()).find("does not exist"),
            std::string::npos);
  EXPECT_NE(ErrorOf("images:" + dir_.string()).find("has no images"), std::string::npos);
  fs::remove_all(dir_ / "right");
  WritePairs(1);  // right/ is gone: only left/ gets an image
  EXPECT_NE(ErrorOf("images:" + dir_.string()).find("right"), std::string::npos);
}

TEST_F(SourceFolder, RefusesCountsOrNamesThatDiffer) {
  WritePairs(3);
  fs::remove(dir_ / "right" / "000002.png");
  const std::string counts = ErrorOf("images:" + dir_.string());
  EXPECT_NE(counts.find("left/ has 3 images but right/ has 2"), std::string::npos) << counts;
  fs::copy_file(dir_ / "left" / "000002.png", dir_ / "right" / "000009.png");
  const std::string names = ErrorOf("images:" + dir_.string());
  EXPECT_NE(names.find("names differ"), std::string::npos) << names;
  EXPECT_NE(names.find("000009.png"), std::string::npos) << names;
}

TEST_F(SourceFolder, RefusesCorruptImagesNamingTheFile) {
  WritePairs(3);
  {
    std::ofstream garbage(dir_ / "right" / "000000.png", std::ios::binary | std::ios::trunc);
    garbage << "this is not a png at all";
  }
  const std::string first = ErrorOf("images:" + dir_.string());
  EXPECT_NE(first.find("right/000000.png"), std::string::npos) << first;
  EXPECT_NE(first.find("corrupt"), std::string::npos) << first;
  WritePairs(3);
  {
    std::ofstream garbage(dir_ / "left" / "000001.png", std::ios::binary | std::ios::trunc);
    garbage << "\x89PNG\r\n\x1a\n garbage";
  }
  ImageFolderSource source(dir_.string(), false);
  StereoFrame frame;
  EXPECT_EQ(source.Next(frame), FrameStatus::kFrame);
  EXPECT_EQ(source.Next(frame), FrameStatus::kFailed);
  EXPECT_NE(source.last_error().find("left/000001.png"), std::string::npos) << source.last_error();
  EXPECT_EQ(source.Next(frame), FrameStatus::kFrame);
  EXPECT_EQ(frame.index, 2);
}

TEST_F(SourceFolder, RefusesLeftRightSizesThatDiffer) {
  WritePairs(2);
  cv::imwrite((dir_ / "right" / "000000.png").string(), cv::Mat(100, 120, CV_8UC1, cv::Scalar(9)));
  const std::string error = ErrorOf("images:" + dir_.string());
  EXPECT_NE(error.find("sizes differ"), std::string::npos) << error;
  EXPECT_NE(error.find("120x100"), std::string::npos) << error;
}

TEST_F(SourceFolder, RefusesMalformedTruth) {
  WritePairs(1);
  std::ofstream(dir_ / "truth.jsonl") << "{\"frame\":0,\"fingertips\":{\"index\":[1,2]}}\n";
  const std::string error = ErrorOf("images:" + dir_.string());
  EXPECT_NE(error.find("truth.jsonl line 1"), std::string::npos) << error;
}

TEST_F(SourceFolder, KeepsItsOwnCalibrationAndRefusesABrokenOne) {
  WritePairs(1);
  auto plain = OpenSource("images:" + dir_.string(), false);
  EXPECT_FALSE(plain->known_calibration().has_value());
  // The synthetic rig's calibration at the images' size, as a recording saves it.
  const StereoCalibration rig = *SyntheticSource("idle", false, {320, 240}).known_calibration();
  SaveCalibration(rig, (dir_ / "stereo.yml").string());
  const auto known = OpenSource("images:" + dir_.string(), false)->known_calibration();
  ASSERT_TRUE(known.has_value());
  EXPECT_EQ(known->image_size, rig.image_size);
  EXPECT_LT(cv::norm(known->T, rig.T, cv::NORM_INF), 1e-12);
  // One made for other images, and a torn file: refused, naming the file.
  SaveCalibration(*SyntheticSource("idle", false, {640, 480}).known_calibration(),
                  (dir_ / "stereo.yml").string());
  EXPECT_NE(ErrorOf("images:" + dir_.string()), "");
  std::ofstream(dir_ / "stereo.yml", std::ios::trunc)
      << "%YAML:1.0\nM1: !!opencv-matrix\n  rows: 3";
  const std::string error = ErrorOf("images:" + dir_.string());
  EXPECT_NE(error.find("stereo.yml"), std::string::npos) << error;
}

TEST_F(SourceFolder, VideoRoundTripMjpg) {
  const cv::Size size(320, 240);
  SyntheticSource synthetic("idle", false, size);
  std::vector<StereoFrame> frames(5);
  const std::string left = (dir_ / "left.avi").string(), right = (dir_ / "right.avi").string();
  {
    cv::VideoWriter lw(left, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 30, size, false);
    cv::VideoWriter rw(right, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 30, size, false);
    ASSERT_TRUE(lw.isOpened() && rw.isOpened());
    for (int i = 0; i < 5; ++i) {
      synthetic.Render(i, frames[i]);
      lw.write(frames[i].left);
      rw.write(frames[i].right);
    }
  }
  auto source = OpenSource("video:" + left + "," + right, false);
  EXPECT_NEAR(source->fps(), 30.0, 0.01);
  const auto read = [](const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  };
  const std::string left_file = read(left);
  StereoFrame frame;
  for (int i = 0; i < 5; ++i) {
    ASSERT_EQ(source->Next(frame), FrameStatus::kFrame);
    ASSERT_EQ(frame.left.size(), size);
    // Motion JPEG is read raw: the frame carries a JPEG the file holds, and its pixels are
    // what decoding that JPEG gives.
    ASSERT_FALSE(frame.left_encoded.empty());
    EXPECT_EQ(frame.left_encoded.format, "jpg");
    const std::string jpeg(frame.left_encoded.bytes.ptr<char>(), frame.left_encoded.bytes.total());
    EXPECT_NE(left_file.find(jpeg), std::string::npos);
    const cv::Mat decoded = cv::imdecode(frame.left_encoded.bytes, cv::IMREAD_UNCHANGED);
    ASSERT_EQ(decoded.type(), frame.left.type());
    EXPECT_EQ(cv::norm(decoded, frame.left, cv::NORM_INF), 0.0);
    cv::Mat grey;
    cv::extractChannel(frame.left, grey, 0);
    EXPECT_LT(cv::norm(grey, frames[i].left, cv::NORM_L1) / size.area(), 4.0);
    EXPECT_EQ(frame.stamp_ns, static_cast<int64_t>(i * 1e9 / 30));
  }
  EXPECT_EQ(source->Next(frame), FrameStatus::kEnd);
  auto looping = OpenSource("video:" + left + "," + right, true);
  for (int i = 0; i < 7; ++i) ASSERT_EQ(looping->Next(frame), FrameStatus::kFrame) << i;
}

TEST_F(SourceFolder, JpegImagesComeWithTheirBytesAndDecodeAsImread) {
  const std::vector<StereoFrame> frames = WritePairs(1);
  std::vector<uchar> jpeg;
  ASSERT_TRUE(cv::imencode(".jpg", frames[0].left, jpeg, {cv::IMWRITE_JPEG_QUALITY, 80}));
  fs::remove(dir_ / "left/000000.png");
  fs::remove(dir_ / "right/000000.png");
  for (const char* side : {"left", "right"})
    std::ofstream(dir_ / side / "000000.jpg", std::ios::binary)
        .write(reinterpret_cast<const char*>(jpeg.data()),
               static_cast<std::streamsize>(jpeg.size()));
  auto source = OpenSource("images:" + dir_.string(), false);
  StereoFrame frame;
  ASSERT_EQ(source->Next(frame), FrameStatus::kFrame);
  ASSERT_FALSE(frame.left_encoded.empty());
  EXPECT_EQ(frame.left_encoded.format, "jpg");
  EXPECT_EQ(std::vector<uchar>(frame.right_encoded.bytes.begin<uchar>(),
                               frame.right_encoded.bytes.end<uchar>()),
            jpeg);
  const cv::Mat want = cv::imread((dir_ / "left/000000.jpg").string(), cv::IMREAD_UNCHANGED);
  ASSERT_EQ(frame.left.size(), want.size());
  EXPECT_EQ(cv::norm(frame.left, want, cv::NORM_INF), 0.0);
  EXPECT_GT(cv::norm(frame.left, frames[0].left, cv::NORM_INF), 0.0);  // it is the JPEG's
}

TEST_F(SourceFolder, VideoMissingOrCorruptFile) {
  const std::string missing =
      ErrorOf("video:" + (dir_ / "a.avi").string() + "," + (dir_ / "b.avi").string());
  EXPECT_NE(missing.find("cannot open video"), std::string::npos) << missing;
  std::ofstream(dir_ / "bad.avi") << "not a video";
  const std::string bad = (dir_ / "bad.avi").string();
  EXPECT_NE(ErrorOf("video:" + bad + "," + bad).find("cannot open video"), std::string::npos);
}

TEST(SourceCameras, MissingDeviceIsAClearError) {
  try {
    OpenSource("cameras:/dev/video99,/dev/video98", false);
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("cannot open camera /dev/video99"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(OpenSource("sbs:/dev/video97@1280x480@30", false), std::runtime_error);
}

TEST(SourceCameras, FormatOptionIsParsedBeforeTheDeviceIsOpened) {
  // A known format gets as far as opening the (missing) device.
  for (const std::string format : {"mjpeg", "yuyv", "device"}) {
    EXPECT_THROW(OpenSource("cameras:/dev/video99,/dev/video98@640x480@30?format=" + format, false),
                 std::runtime_error)
        << format;
    EXPECT_THROW(OpenSource("sbs:/dev/video97?format=" + format, false), std::runtime_error)
        << format;
  }
  // An unknown one, or an unknown option, is a spec error naming the formats.
  for (const std::string spec : {"cameras:0,1?format=h264", "cameras:0,1@640x480?fps=30",
                                 "cameras:0,1?format=", "sbs:0?format=MJPEG"}) {
    try {
      OpenSource(spec, false);
      ADD_FAILURE() << "accepted '" << spec << "'";
    } catch (const std::invalid_argument& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("format"), std::string::npos) << what;
      EXPECT_NE(what.find("valid sources: synthetic"), std::string::npos) << what;
    }
  }
}

TEST(SourceSpec, BadSpecsListTheValidForms) {
  for (const std::string spec : {"", "foo", "images", "images:", "video:a.avi", "video:a,b,c",
                                 "cameras:0", "cameras:0,1@12x", "cameras:0,1@640x480@fast", "sbs:",
                                 "sbs:0,1", "synthetic:", "synthetic:idle@big", "cameras:,1"}) {
    try {
      OpenSource(spec, false);
      ADD_FAILURE() << "accepted '" << spec << "'";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("valid sources: synthetic"), std::string::npos)
          << e.what();
    }
  }
}

TEST(SourceSpec, SyntheticSpecs) {
  try {
    OpenSource("synthetic:juggle", false);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(
                  "scenarios: idle, button-press, pinch, grasp, calibration, demo"),
              std::string::npos)
        << e.what();
  }
  auto demo = OpenSource("synthetic", true);
  EXPECT_EQ(demo->Describe(), "synthetic:demo");
  ASSERT_TRUE(demo->known_calibration().has_value());
  auto small = OpenSource("synthetic:pinch@640x480", false);
  StereoFrame frame;
  ASSERT_EQ(small->Next(frame), FrameStatus::kFrame);
  EXPECT_EQ(frame.left.size(), cv::Size(640, 480));
  EXPECT_EQ(small->known_calibration()->image_size, cv::Size(640, 480));
}

}  // namespace
}  // namespace teleop::vision

namespace teleop::vision {
namespace {

class SourceCutOff : public SourceFolder {
 protected:
  /// frames.jsonl with `count` complete lines (stamps 1000 + i) and, if `torn`, half a line more.
  void WriteLines(int count, bool torn) {
    std::ofstream out(dir_ / "frames.jsonl", std::ios::binary);
    for (int i = 0; i < count; ++i)
      out << "{\"frame\":" << i << ",\"stamp_ns\":" << 1000 + i << "}\n";
    if (torn) out << "{\"frame\":" << count << ",\"stamp_";
  }
  std::vector<int64_t> Stamps() {
    auto source = OpenSource("images:" + dir_.string(), false);
    std::vector<int64_t> stamps;
    StereoFrame frame;
    for (FrameStatus s; (s = source->Next(frame)) != FrameStatus::kEnd;) {
      EXPECT_EQ(s, FrameStatus::kFrame);
      if (s != FrameStatus::kFrame || stamps.size() > 10) break;
      stamps.push_back(frame.stamp_ns);
    }
    return stamps;
  }
};

TEST_F(SourceCutOff, RecordingCutOffMidFramePlaysUpToItsLastCompleteFrame) {
  WritePairs(5);
  WriteLines(4, true);                        // frame 4's line torn mid-write
  fs::remove(dir_ / "right" / "000004.png");  // and its right image never written
  EXPECT_EQ(Stamps(), (std::vector<int64_t>{1000, 1001, 1002, 1003}));
  // Torn line alone (both images of frame 4 there): frame 4 is still incomplete.
  WritePairs(5);
  EXPECT_EQ(Stamps(), (std::vector<int64_t>{1000, 1001, 1002, 1003}));
}

TEST_F(SourceCutOff, HolesInsideARecordingAreStillRefused) {
  WritePairs(5);
  WriteLines(5, false);
  fs::remove(dir_ / "right" / "000001.png");  // not a cut-off tail: a missing frame inside
  EXPECT_NE(ErrorOf("images:" + dir_.string()).find("right/ has 4"), std::string::npos)
      << ErrorOf("images:" + dir_.string());
  WritePairs(5);
  {
    std::ofstream out(dir_ / "frames.jsonl", std::ios::binary);
    out << "{\"frame\":0,\"stamp_ns\":1000}\n{\"frame\":1,\"sta\n{\"frame\":2,\"stamp_ns\":1002}\n";
  }
  EXPECT_NE(ErrorOf("images:" + dir_.string()).find("line 2"),
            std::string::npos);  // torn inside: malformed
}

}  // namespace
}  // namespace teleop::vision

namespace teleop::vision {
namespace {

TEST_F(SourceFolder, PerCameraStampsGiveTheSkew) {
  WritePairs(3);
  {
    std::ofstream stamps(dir_ / "frames.jsonl");
    // Frame 0 as a recording of one stamp, frames 1 and 2 with each camera's.
    stamps
        << R"({"frame":0,"stamp_ns":1000})"
        << "\n"
        << R"({"frame":1,"stamp_ns":26000000,"left_stamp_ns":21000000,"right_stamp_ns":26000000})"
        << "\n"
        << R"({"frame":2,"left_stamp_ns":50000000,"right_stamp_ns":47000000})"
        << "\n";
  }
  ImageFolderSource source(dir_.string(), false);
  StereoFrame frame;
  ASSERT_EQ(source.Next(frame), FrameStatus::kFrame);
  EXPECT_EQ(frame.stamp_ns, 1000);
  EXPECT_EQ(frame.skew_ns, 0);
  ASSERT_EQ(source.Next(frame), FrameStatus::kFrame);
  EXPECT_EQ(frame.stamp_ns, 26000000);
  EXPECT_EQ(frame.skew_ns, 5000000);
  EXPECT_EQ(frame.LeftStampNs(), 21000000);
  ASSERT_EQ(source.Next(frame), FrameStatus::kFrame);
  EXPECT_EQ(frame.stamp_ns, 50000000);  // the later camera: here the left
  EXPECT_EQ(frame.RightStampNs(), 47000000);
}

TEST_F(SourceFolder, BadPerCameraStampsAreRefused) {
  WritePairs(1);
  for (const char* line :
       {R"({"frame":0,"left_stamp_ns":5})", R"({"frame":0,"left_stamp_ns":-1,"right_stamp_ns":5})",
        R"({"frame":0,"left_stamp_ns":1.5,"right_stamp_ns":5})"}) {
    std::ofstream(dir_ / "frames.jsonl") << line << "\n";
    EXPECT_THROW(ImageFolderSource(dir_.string(), false), std::runtime_error) << line;
  }
}

}  // namespace
}  // namespace teleop::vision

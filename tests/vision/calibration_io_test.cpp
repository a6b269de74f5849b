#include <gtest/gtest.h>
#include <stdlib.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <opencv2/calib3d.hpp>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "common/atomic_file.h"
#include "vision/stereo_calibration.h"

namespace teleop::vision {
namespace {

namespace fs = std::filesystem;

const std::vector<std::string> kMatrixKeys = {"M1", "D1", "M2", "D2", "R",  "T", "E",
                                              "F",  "R1", "R2", "P1", "P2", "Q"};
const std::vector<std::string> kIntKeys = {"image_width", "image_height", "pairs_used",
                                           "board_cols", "board_rows"};
const std::vector<std::string> kRealKeys = {"rms", "epipolar_error", "square_size"};

/// A consistent rig: 640x480, f = 500 px, 60 mm baseline, slight rotation.
StereoCalibration MakeCalibration() {
  StereoCalibration c;
  c.image_size = {640, 480};
  c.M1 = (cv::Mat_<double>(3, 3) << 500, 0, 320, 0, 501, 240, 0, 0, 1);
  c.M2 = (cv::Mat_<double>(3, 3) << 502, 0, 318, 0, 503, 242, 0, 0, 1);
  c.D1 = (cv::Mat_<double>(1, 5) << -0.2, 0.05, 0.001, -0.0005, 0.01);
  c.D2 = (cv::Mat_<double>(1, 5) << -0.21, 0.06, 0.0, 0.0002, 0.0);
  cv::Rodrigues(cv::Vec3d(0.01, -0.02, 0.005), c.R);
  c.T = (cv::Mat_<double>(3, 1) << -0.06, 0.0005, 0.001);
  const cv::Mat tx =
      (cv::Mat_<double>(3, 3) << 0, -c.T.at<double>(2), c.T.at<double>(1), c.T.at<double>(2), 0,
       -c.T.at<double>(0), -c.T.at<double>(1), c.T.at<double>(0), 0);
  c.E = tx * c.R;
  c.F = c.M2.inv().t() * c.E * c.M1.inv();
  cv::stereoRectify(c.M1, c.D1, c.M2, c.D2, c.image_size, c.R, c.T, c.R1, c.R2, c.P1, c.P2, c.Q);
  c.rms = 0.25;
  c.epipolar_error = 0.125;
  c.pairs_used = 13;
  c.board_cols = 9;
  c.board_rows = 6;
  c.square_size = 0.025;
  return c;
}

void ExpectSame(const StereoCalibration& a, const StereoCalibration& b) {
  EXPECT_EQ(a.image_size, b.image_size);
  const std::vector<std::pair<const cv::Mat*, const cv::Mat*>> mats = {
      {&a.M1, &b.M1}, {&a.D1, &b.D1}, {&a.M2, &b.M2}, {&a.D2, &b.D2}, {&a.R, &b.R},
      {&a.T, &b.T},   {&a.E, &b.E},   {&a.F, &b.F},   {&a.R1, &b.R1}, {&a.R2, &b.R2},
      {&a.P1, &b.P1}, {&a.P2, &b.P2}, {&a.Q, &b.Q}};
  for (size_t i = 0; i < mats.size(); ++i) {
    SCOPED_TRACE(kMatrixKeys[i]);
    ASSERT_EQ(mats[i].first->size(), mats[i].second->size());
    EXPECT_LE(cv::norm(*mats[i].first, *mats[i].second, cv::NORM_INF), 1e-12);
  }
  EXPECT_DOUBLE_EQ(a.rms, b.rms);
  EXPECT_DOUBLE_EQ(a.epipolar_error, b.epipolar_error);
  EXPECT_EQ(a.pairs_used, b.pairs_used);
  EXPECT_EQ(a.board_cols, b.board_cols);
  EXPECT_EQ(a.board_rows, b.board_rows);
  EXPECT_DOUBLE_EQ(a.square_size, b.square_size);
}

/// The message of the std::runtime_error `f` throws ("" if it throws nothing).
std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

class CalibrationIo : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string pattern = (fs::temp_directory_path() / "calib_io_XXXXXX").string();
    ASSERT_NE(::mkdtemp(pattern.data()), nullptr);
    dir_ = pattern;
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string Path(const std::string& name) const { return (dir_ / name).string(); }

  /// Writes every key of MakeCalibration() except `skip`; `key` is written by `custom`.
  std::string WriteFile(const std::string& name, const std::string& skip,
                        const std::string& key = "",
                        const std::function<void(cv::FileStorage&)>& custom = {}) const {
    const StereoCalibration c = MakeCalibration();
    const std::string path = Path(name);
    cv::FileStorage out(path, cv::FileStorage::WRITE);
    const auto put = [&](const std::string& k, const auto& value) {
      if (k == skip) return;
      out << k;
      if (k == key)
        custom(out);
      else
        out << value;
    };
    put("image_width", c.image_size.width);
    put("image_height", c.image_size.height);
    const std::vector<const cv::Mat*> mats = {&c.M1, &c.D1, &c.M2, &c.D2, &c.R,  &c.T, &c.E,
                                              &c.F,  &c.R1, &c.R2, &c.P1, &c.P2, &c.Q};
    for (size_t i = 0; i < mats.size(); ++i) put(kMatrixKeys[i], *mats[i]);
    put("rms", c.rms);
    put("epipolar_error", c.epipolar_error);
    put("pairs_used", c.pairs_used);
    put("board_cols", c.board_cols);
    put("board_rows", c.board_rows);
    put("square_size", c.square_size);
    return path;
  }

  fs::path dir_;
};

TEST_F(CalibrationIo, RoundTripsYamlXmlAndJson) {
  const StereoCalibration c = MakeCalibration();
  for (const std::string name : {"a.yml", "b.yaml", "c.xml", "d.json"}) {
    SCOPED_TRACE(name);
    SaveCalibration(c, Path(name));
    ExpectSame(c, LoadCalibration(Path(name)));
  }
  std::ifstream xml(Path("c.xml"));
  std::string first_line;
  std::getline(xml, first_line);
  EXPECT_NE(first_line.find("<?xml"), std::string::npos);
}

TEST_F(CalibrationIo, RoundTripsThroughStrings) {
  const StereoCalibration c = MakeCalibration();
  for (const std::string format : {"yaml", "xml", "json"}) {
    SCOPED_TRACE(format);
    ExpectSame(c, LoadCalibrationFromString(CalibrationToString(c, format)));
  }
  EXPECT_THROW(CalibrationToString(c, "toml"), std::invalid_argument);
}

TEST_F(CalibrationIo, LeavesNoTemporaryFilesAndOverwrites) {
  StereoCalibration c = MakeCalibration();
  SaveCalibration(c, Path("rig.yml"));
  c.rms = 0.5;
  SaveCalibration(c, Path("rig.yml"));
  EXPECT_DOUBLE_EQ(LoadCalibration(Path("rig.yml")).rms, 0.5);
  std::vector<std::string> names;
  for (const auto& entry : fs::directory_iterator(dir_))
    names.push_back(entry.path().filename().string());
  EXPECT_EQ(names, std::vector<std::string>{"rig.yml"});
}

TEST_F(CalibrationIo, EveryMissingKeyIsNamed) {
  std::vector<std::string> keys = kMatrixKeys;
  keys.insert(keys.end(), kIntKeys.begin(), kIntKeys.end());
  keys.insert(keys.end(), kRealKeys.begin(), kRealKeys.end());
  ASSERT_EQ(keys.size(), 21u);
  for (const std::string& key : keys) {
    SCOPED_TRACE(key);
    const std::string path = WriteFile("missing_" + key + ".yml", key);
    const std::string error = ErrorOf([&] { LoadCalibration(path); });
    EXPECT_NE(error.find("'" + key + "'"), std::string::npos) << error;
    EXPECT_NE(error.find("missing"), std::string::npos) << error;
    EXPECT_NE(error.find(path), std::string::npos) << error;
  }
}

TEST_F(CalibrationIo, WrongTypesAreNamed) {
  for (const std::string& key : kMatrixKeys) {
    SCOPED_TRACE(key);
    const std::string path =
        WriteFile("type_" + key + ".yml", "", key, [](cv::FileStorage& f) { f << 3.5; });
    const std::string error = ErrorOf([&] { LoadCalibration(path); });
    EXPECT_NE(error.find("'" + key + "' must be a matrix"), std::string::npos) << error;
  }
  std::vector<std::string> numbers = kIntKeys;
  numbers.insert(numbers.end(), kRealKeys.begin(), kRealKeys.end());
  for (const std::string& key : numbers) {
    SCOPED_TRACE(key);
    const std::string as_text =
        WriteFile("text_" + key + ".yml", "", key, [](cv::FileStorage& f) { f << "abc"; });
    EXPECT_NE(ErrorOf([&] { LoadCalibration(as_text); }).find("'" + key + "' must be"),
              std::string::npos);
    const std::string as_matrix = WriteFile("mat_" + key + ".xml", "", key, [](cv::FileStorage& f) {
      f << cv::Mat::eye(3, 3, CV_64F);
    });
    EXPECT_NE(ErrorOf([&] { LoadCalibration(as_matrix); }).find("'" + key + "' must be"),
              std::string::npos);
  }
  const std::string real_width =
      WriteFile("real_width.yml", "", "image_width", [](cv::FileStorage& f) { f << 640.5; });
  EXPECT_NE(ErrorOf([&] { LoadCalibration(real_width); }).find("'image_width' must be an integer"),
            std::string::npos);
}

TEST_F(CalibrationIo, WrongShapesAreNamed) {
  for (const std::string& key : kMatrixKeys) {
    SCOPED_TRACE(key);
    const StereoCalibration c = MakeCalibration();
    const bool distortion = key == "D1" || key == "D2";
    const cv::Mat bad = distortion ? cv::Mat::zeros(1, 3, CV_64F) : cv::Mat::eye(2, 3, CV_64F);
    const std::string path =
        WriteFile("shape_" + key + ".yml", "", key, [&](cv::FileStorage& f) { f << bad; });
    const std::string error = ErrorOf([&] { LoadCalibration(path); });
    EXPECT_NE(error.find("'" + key + "' must be"), std::string::npos) << error;
    EXPECT_NE(error.find("got " + std::to_string(bad.rows) + "x" + std::to_string(bad.cols)),
              std::string::npos)
        << error;
  }
  const std::string d_matrix = WriteFile(
      "d_matrix.yml", "", "D2", [](cv::FileStorage& f) { f << cv::Mat::zeros(2, 5, CV_64F); });
  EXPECT_NE(ErrorOf([&] { LoadCalibration(d_matrix); }).find("'D2' must be 1xN"),
            std::string::npos);
  const std::string t_row = WriteFile(
      "t_row.yml", "", "T", [](cv::FileStorage& f) { f << cv::Mat::zeros(1, 3, CV_64F); });
  EXPECT_NE(ErrorOf([&] { LoadCalibration(t_row); }).find("'T' must be 3x1"), std::string::npos);
}

TEST_F(CalibrationIo, AcceptsEveryOpenCvDistortionLength) {
  for (const int n : {4, 5, 8, 12, 14}) {
    SCOPED_TRACE(n);
    const cv::Mat column = cv::Mat::zeros(n, 1, CV_64F);
    const std::string path = WriteFile("d" + std::to_string(n) + ".yml", "", "D1",
                                       [&](cv::FileStorage& f) { f << column; });
    const StereoCalibration c = LoadCalibration(path);
    EXPECT_EQ(c.D1.size(), cv::Size(n, 1));
  }
}

TEST_F(CalibrationIo, BadValuesAreNamed) {
  const auto error_for = [&](const std::string& key,
                             const std::function<void(cv::FileStorage&)>& custom) {
    return ErrorOf([&] { LoadCalibration(WriteFile("bad_" + key + ".yml", "", key, custom)); });
  };
  cv::Mat nan_m1 = MakeCalibration().M1.clone();
  nan_m1.at<double>(0, 2) = std::nan("");
  EXPECT_NE(
      error_for("M1", [&](cv::FileStorage& f) { f << nan_m1; }).find("'M1' has a non-finite value"),
      std::string::npos);
  EXPECT_NE(error_for("rms", [](cv::FileStorage& f) { f << std::nan(""); }).find("'rms'"),
            std::string::npos);
  EXPECT_NE(error_for("image_width", [](cv::FileStorage& f) { f << 0; })
                .find("'image_width' must be positive"),
            std::string::npos);
  EXPECT_NE(error_for("square_size", [](cv::FileStorage& f) { f << -0.01; }).find("'square_size'"),
            std::string::npos);
  EXPECT_NE(error_for("board_rows", [](cv::FileStorage& f) { f << 1; }).find("'board_rows'"),
            std::string::npos);
  const cv::Mat not_rotation = 2.0 * cv::Mat::eye(3, 3, CV_64F);
  EXPECT_NE(
      error_for("R", [&](cv::FileStorage& f) { f << not_rotation; }).find("'R' is not a rotation"),
      std::string::npos);
  const cv::Mat no_focal = cv::Mat::eye(3, 3, CV_64F) * 0.0;
  EXPECT_NE(error_for("M2", [&](cv::FileStorage& f) { f << no_focal; }).find("'M2'"),
            std::string::npos);
}

TEST_F(CalibrationIo, UnreadableFilesAreRefusedClearly) {
  const std::string missing = Path("nope.yml");
  EXPECT_NE(ErrorOf([&] { LoadCalibration(missing); }).find(missing), std::string::npos);
  std::ofstream(Path("garbage.yml")) << "%YAML:1.0\n---\nM1: [unclosed\n  : : {\n";
  EXPECT_NE(ErrorOf([&] { LoadCalibration(Path("garbage.yml")); }).find(Path("garbage.yml")),
            std::string::npos);
  std::ofstream(Path("list.yml")) << "%YAML:1.0\n---\n- 1\n- 2\n";
  EXPECT_FALSE(ErrorOf([&] { LoadCalibration(Path("list.yml")); }).empty());
  EXPECT_NE(ErrorOf([] { LoadCalibrationFromString("", "upload.yml"); }).find("upload.yml"),
            std::string::npos);
  EXPECT_NE(ErrorOf([] {
              LoadCalibrationFromString("<opencv_storage><M1>", "upload.xml");
            }).find("upload.xml"),
            std::string::npos);
}

TEST_F(CalibrationIo, FailedSaveIntoMissingFolderWritesNothing) {
  const std::string path = Path("no_such_dir/rig.yml");
  const std::string error = ErrorOf([&] { SaveCalibration(MakeCalibration(), path); });
  EXPECT_NE(error.find(path), std::string::npos) << error;
  EXPECT_FALSE(fs::exists(Path("no_such_dir")));
}

TEST_F(CalibrationIo, FailedSaveKeepsThePreviousFile) {
  const StereoCalibration good = MakeCalibration();
  SaveCalibration(good, Path("rig.yml"));
  std::stringstream before;
  before << std::ifstream(Path("rig.yml")).rdbuf();
  StereoCalibration broken = good;
  broken.M1 = good.M1.clone();
  broken.M1.at<double>(0, 0) = std::numeric_limits<double>::infinity();
  EXPECT_NE(ErrorOf([&] { SaveCalibration(broken, Path("rig.yml")); }).find("'M1'"),
            std::string::npos);
  std::stringstream after;
  after << std::ifstream(Path("rig.yml")).rdbuf();
  EXPECT_EQ(before.str(), after.str());
  // The rename itself fails when the target is a non-empty folder: no temp file is left.
  fs::create_directories(Path("taken.yml/inside"));
  EXPECT_FALSE(ErrorOf([&] { SaveCalibration(good, Path("taken.yml")); }).empty());
  size_t entries = 0;
  for (const auto& entry : fs::directory_iterator(dir_))
    entries += entry.path().filename().string()[0] == '.';
  EXPECT_EQ(entries, 0u);
  EXPECT_NE(ErrorOf([&] { SaveCalibration(good, Path("rig.txt")); }).find("extension"),
            std::string::npos);
  EXPECT_FALSE(fs::exists(Path("rig.txt")));
}

TEST(CalibrationIoChecks, ImageSizeAndBaseline) {
  const StereoCalibration c = MakeCalibration();
  EXPECT_NO_THROW(CheckImageSize(c, {640, 480}));
  const std::string error = ErrorOf([&] { CheckImageSize(c, {1280, 720}); });
  EXPECT_NE(error.find("640x480"), std::string::npos) << error;
  EXPECT_NE(error.find("1280x720"), std::string::npos) << error;
  EXPECT_NEAR(c.BaselineM(), std::sqrt(0.06 * 0.06 + 0.0005 * 0.0005 + 0.001 * 0.001), 1e-15);
  EXPECT_NO_THROW(ValidateCalibration(c, "test"));
  StereoCalibration zero = c;
  zero.T = cv::Mat::zeros(3, 1, CV_64F);
  EXPECT_THROW(ValidateCalibration(zero, "test"), std::runtime_error);
}

TEST(CalibrationIoChecks, CommittedFixtureLoads) {
  const StereoCalibration c =
      LoadCalibration(std::string(TELEOP_TEST_DATA_DIR) + "/calib_opencv_doc.yml");
  EXPECT_EQ(c.image_size, cv::Size(640, 480));
  EXPECT_EQ(c.pairs_used, 13);
  EXPECT_LE(c.rms, 0.5);
  EXPECT_GT(c.BaselineM(), 0.07);
  EXPECT_LT(c.BaselineM(), 0.10);
}

}  // namespace
}  // namespace teleop::vision

namespace teleop::vision {
namespace {

/// Bytes of `path` ("" if it does not exist).
std::string FileText(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

TEST(CalibrationIoFaults, SaveInterruptedAtAnyPointKeepsThePreviousFile) {
  const fs::path dir =
      fs::temp_directory_path() / ("teleop_calib_fault_" + std::to_string(getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string path = (dir / "rig.yml").string();
  StereoCalibration good = MakeCalibration();
  SaveCalibration(good, path);
  const std::string before = FileText(path);
  StereoCalibration next = good;
  next.rms = 0.123456;
  const std::string next_text = CalibrationToString(next, "yaml");
  ASSERT_GT(next_text.size(), 100u);
  std::vector<long long> cuts = {0, 1, 2};
  for (size_t n = 37; n < next_text.size(); n += 211) cuts.push_back(static_cast<long long>(n));
  cuts.push_back(static_cast<long long>(next_text.size()) - 1);
  for (const long long cut : cuts) {
    common::SetAtomicWriteFaultForTesting(cut);
    std::string error;
    try {
      SaveCalibration(next, path);
    } catch (const std::runtime_error& e) {
      error = e.what();
    }
    EXPECT_NE(error.find("injected fault"), std::string::npos) << cut << ": " << error;
    EXPECT_EQ(FileText(path), before) << "cut after " << cut << " bytes";
    EXPECT_NO_THROW(LoadCalibration(path));
  }
  common::SetAtomicWriteFaultForTesting(-1, true);  // everything written, the rename never happens
  EXPECT_THROW(SaveCalibration(next, path), std::runtime_error);
  EXPECT_EQ(FileText(path), before);
  common::SetAtomicWriteFaultForTesting(-1, false);
  size_t leftovers = 0;
  for (const auto& entry : fs::directory_iterator(dir))
    leftovers += entry.path().filename() != "rig.yml";
  EXPECT_EQ(leftovers, 0u);     // no temp file left behind by any failure
  SaveCalibration(next, path);  // the seam is off again: the save goes through
  EXPECT_DOUBLE_EQ(LoadCalibration(path).rms, 0.123456);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace teleop::vision

#include "vision/stereo_calibration.h"

#include "common/atomic_file.h"


#include <algorithm>
#include <array>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <stdexcept>

namespace teleop::vision {

namespace {

using SC = StereoCalibration;

/// A matrix key: rows x cols; cols == 0 marks a distortion vector (1xN or Nx1).
struct MatrixKey {
  const char* key;
  cv::Mat SC::*member;
  int rows, cols;
};

constexpr std::array<MatrixKey, 13> kMatrixKeys = {{
    {"M1", &SC::M1, 3, 3},
    {"D1", &SC::D1, 1, 0},
    {"M2", &SC::M2, 3, 3},
    {"D2", &SC::D2, 1, 0},
    {"R", &SC::R, 3, 3},
    {"T", &SC::T, 3, 1},
    {"E", &SC::E, 3, 3},
    {"F", &SC::F, 3, 3},
    {"R1", &SC::R1, 3, 3},
    {"R2", &SC::R2, 3, 3},
    {"P1", &SC::P1, 3, 4},
    {"P2", &SC::P2, 3, 4},
    {"Q", &SC::Q, 4, 4},
}};

constexpr std::array<int, 5> kDistortionSizes = {4, 5, 8, 12, 14};

[[noreturn]] void Fail(const std::string& where, const std::string& key, const std::string& what) {
  throw std::runtime_error(where + ": key '" + key + "' " + what);
}

std::string Shape(const cv::Mat& m) {
  return std::to_string(m.rows) + "x" + std::to_string(m.cols);
}

void CheckMatrix(const cv::Mat& m, const MatrixKey& spec, const std::string& where) {
  if (m.empty()) Fail(where, spec.key, "is empty");
  if (m.type() != CV_64FC1) Fail(where, spec.key, "must be a single-channel double matrix");
  if (spec.cols == 0) {
    const int n = static_cast<int>(m.total());
    const bool vector = m.rows == 1 || m.cols == 1;
    if (!vector ||
        std::find(kDistortionSizes.begin(), kDistortionSizes.end(), n) == kDistortionSizes.end())
      Fail(where, spec.key, "must be 1xN or Nx1 with N in {4,5,8,12,14}, got " + Shape(m));
  } else if (m.rows != spec.rows || m.cols != spec.cols) {
    Fail(where, spec.key,
         "must be " + std::to_string(spec.rows) + "x" + std::to_string(spec.cols) + ", got " +
             Shape(m));
  }
  if (!cv::checkRange(m, true)) Fail(where, spec.key, "has a non-finite value");
}

void CheckCameraMatrix(const cv::Mat& m, const char* key, const std::string& where) {
  if (!(m.at<double>(0, 0) > 0.0 && m.at<double>(1, 1) > 0.0))
    Fail(where, key, "must have positive focal lengths");
  if (std::abs(m.at<double>(2, 2) - 1.0) > 1e-9) Fail(where, key, "must have M(2,2) = 1");
}

void CheckRotation(const cv::Mat& r, const char* key, const std::string& where) {
  const double off = cv::norm(r.t() * r - cv::Mat::eye(3, 3, CV_64F));
  if (off > 1e-6 || cv::determinant(r) <= 0.0) Fail(where, key, "is not a rotation matrix");
}

void CheckScalars(const SC& c, const std::string& where) {
  if (c.image_size.width <= 0) Fail(where, "image_width", "must be positive");
  if (c.image_size.height <= 0) Fail(where, "image_height", "must be positive");
  if (c.board_cols < 2) Fail(where, "board_cols", "must be at least 2");
  if (c.board_rows < 2) Fail(where, "board_rows", "must be at least 2");
  if (c.pairs_used < 0) Fail(where, "pairs_used", "must not be negative");
  if (!std::isfinite(c.square_size) || c.square_size <= 0.0)
    Fail(where, "square_size", "must be a positive finite number");
  if (!std::isfinite(c.rms) || c.rms < 0.0)
    Fail(where, "rms", "must be a non-negative finite number");
  if (!std::isfinite(c.epipolar_error) || c.epipolar_error < 0.0)
    Fail(where, "epipolar_error", "must be a non-negative finite number");
}

/// Reads one matrix node into CV_64F, distortion vectors as 1xN.
cv::Mat ReadMatrix(const cv::FileNode& node, const MatrixKey& spec, const std::string& where) {
  if (node.empty() || node.isNone()) Fail(where, spec.key, "is missing");
  if (!node.isMap() || !node["rows"].isInt() || !node["cols"].isInt() || !node["dt"].isString() ||
      !node["data"].isSeq())
    Fail(where, spec.key, "must be a matrix (opencv-matrix with rows, cols, dt, data)");
  const size_t count = static_cast<size_t>(static_cast<int>(node["rows"])) *
                       static_cast<size_t>(std::max(0, static_cast<int>(node["cols"])));
  if (node["data"].size() != count)
    Fail(where, spec.key, "has a data length that does not match rows x cols");
  cv::Mat m;
  try {
    cv::read(node, m);
  } catch (const cv::Exception& e) {
    Fail(where, spec.key, std::string("is not a valid matrix: ") + e.err);
  }
  if (m.empty()) Fail(where, spec.key, "is an empty matrix");
  if (m.channels() != 1) Fail(where, spec.key, "must be a single-channel matrix");
  m.convertTo(m, CV_64F);
  if (spec.cols == 0 && m.cols == 1) m = m.t();
  return m;
}

int ReadInt(const cv::FileNode& node, const char* key, const std::string& where) {
  if (node.empty() || node.isNone()) Fail(where, key, "is missing");
  if (!node.isInt()) Fail(where, key, "must be an integer");
  return static_cast<int>(node);
}

double ReadReal(const cv::FileNode& node, const char* key, const std::string& where) {
  if (node.empty() || node.isNone()) Fail(where, key, "is missing");
  if (!node.isReal() && !node.isInt()) Fail(where, key, "must be a number");
  return static_cast<double>(node);
}

SC ReadAll(const cv::FileStorage& fs, const std::string& where) {
  const cv::FileNode root = fs.root();
  if (!root.isMap())
    throw std::runtime_error(where + ": not a calibration file (the top level is not a map)");
  SC c;
  c.image_size.width = ReadInt(root["image_width"], "image_width", where);
  c.image_size.height = ReadInt(root["image_height"], "image_height", where);
  for (const MatrixKey& spec : kMatrixKeys)
    c.*spec.member = ReadMatrix(root[spec.key], spec, where);
  c.rms = ReadReal(root["rms"], "rms", where);
  c.epipolar_error = ReadReal(root["epipolar_error"], "epipolar_error", where);
  c.pairs_used = ReadInt(root["pairs_used"], "pairs_used", where);
  c.board_cols = ReadInt(root["board_cols"], "board_cols", where);
  c.board_rows = ReadInt(root["board_rows"], "board_rows", where);
  c.square_size = ReadReal(root["square_size"], "square_size", where);
  ValidateCalibration(c, where);
  return c;
}

std::string Serialize(const SC& c, const std::string& format, const std::string& where) {
  int flags = cv::FileStorage::WRITE | cv::FileStorage::MEMORY;
  if (format == "yaml")
    flags |= cv::FileStorage::FORMAT_YAML;
  else if (format == "xml")
    flags |= cv::FileStorage::FORMAT_XML;
  else if (format == "json")
    flags |= cv::FileStorage::FORMAT_JSON;
  else
    throw std::invalid_argument("unknown calibration format '" + format +
                                "' (use yaml, xml or json)");
  ValidateCalibration(c, where);
  cv::FileStorage fs(".yml", flags);
  fs << "image_width" << c.image_size.width << "image_height" << c.image_size.height;
  for (const MatrixKey& spec : kMatrixKeys) fs << spec.key << c.*spec.member;
  fs << "rms" << c.rms << "epipolar_error" << c.epipolar_error << "pairs_used" << c.pairs_used;
  fs << "board_cols" << c.board_cols << "board_rows" << c.board_rows << "square_size"
     << c.square_size;
  return fs.releaseAndGetString();
}

std::string FormatForPath(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char ch) { return std::tolower(ch); });
  if (ext == ".yml" || ext == ".yaml") return "yaml";
  if (ext == ".xml") return "xml";
  if (ext == ".json") return "json";
  throw std::runtime_error(path +
                           ": unknown calibration file extension (use .yml, .yaml, .xml or .json)");
}

}  // namespace

double StereoCalibration::BaselineM() const { return T.empty() ? 0.0 : cv::norm(T); }

void ValidateCalibration(const StereoCalibration& c, const std::string& where) {
  CheckScalars(c, where);
  for (const MatrixKey& spec : kMatrixKeys) CheckMatrix(c.*spec.member, spec, where);
  CheckCameraMatrix(c.M1, "M1", where);
  CheckCameraMatrix(c.M2, "M2", where);
  CheckRotation(c.R, "R", where);
  CheckRotation(c.R1, "R1", where);
  CheckRotation(c.R2, "R2", where);
  if (!(cv::norm(c.T) > 0.0)) Fail(where, "T", "must not be zero (no baseline)");
}

std::string CalibrationToString(const StereoCalibration& calibration, const std::string& format) {
  return Serialize(calibration, format, "calibration");
}


void SaveCalibration(const StereoCalibration& calibration, const std::string& path) {
  common::WriteFileAtomically(path, Serialize(calibration, FormatForPath(path), "cannot save " + path));
}

namespace {

/// The text OpenCV's FileStorage gets: cut at a NUL byte (where OpenCV stops reading
/// anyway) and with CR LF and lone CR turned into LF (as XML itself normalizes line ends).
/// OpenCV 4.6's XML parser reads through a null pointer when a tag is cut off: when the
/// text ends inside a tag (e.g. right after an attribute's '='), or when a lone CR inside
/// a tag makes it look for a next line that is not there (both found by tests/fuzz
/// calibration_fuzz). So XML that does not end with '>' is refused here, naming `where`.
std::string TextForOpenCv(const std::string& text, const std::string& where) {
  const std::string_view seen(text.data(), std::min(text.size(), text.find('\0')));
  std::string out;
  out.reserve(seen.size());
  for (size_t i = 0; i < seen.size(); ++i) {
    if (seen[i] != '\r') {
      out += seen[i];
    } else if (i + 1 == seen.size() || seen[i + 1] != '\n') {
      out += '\n';
    }
  }
  const size_t first = out.find_first_not_of(" \t\n");
  if (first != std::string::npos && out[first] == '<' && out[out.find_last_not_of(" \t\n")] != '>')
    throw std::runtime_error(where +
                             ": cannot parse calibration: truncated XML (does not end with '>')");
  return out;
}

}  // namespace

StereoCalibration LoadCalibration(const std::string& path) {
  if (!std::filesystem::is_regular_file(path))
    throw std::runtime_error(path + ": calibration file not found or not a regular file");
  std::ifstream in(path, std::ios::binary);
  const std::string text = TextForOpenCv(std::string(std::istreambuf_iterator<char>(in), {}), path);
  if (text.empty()) throw std::runtime_error(path + ": empty calibration file");
  cv::FileStorage fs;
  try {
    if (!fs.open(text, cv::FileStorage::READ | cv::FileStorage::MEMORY))
      throw std::runtime_error(path + ": cannot open calibration file");
  } catch (const cv::Exception& e) {
    throw std::runtime_error(path + ": cannot parse calibration file: " + e.err);
  } catch (const std::logic_error& e) {
    // OpenCV's parser throws e.g. length_error on some corrupt files
    throw std::runtime_error(path + ": cannot parse calibration file: " + e.what());
  }
  return ReadAll(fs, path);
}

StereoCalibration LoadCalibrationFromString(const std::string& text, const std::string& name) {
  const std::string clean = TextForOpenCv(text, name);
  if (clean.empty()) throw std::runtime_error(name + ": empty calibration");
  cv::FileStorage fs;
  try {
    if (!fs.open(clean, cv::FileStorage::READ | cv::FileStorage::MEMORY))
      throw std::runtime_error(name + ": cannot read calibration");
  } catch (const cv::Exception& e) {
    throw std::runtime_error(name + ": cannot parse calibration: " + e.err);
  } catch (const std::logic_error& e) {
    // OpenCV's parser throws e.g. length_error on some corrupt text
    throw std::runtime_error(name + ": cannot parse calibration: " + e.what());
  }
  return ReadAll(fs, name);
}

void CheckImageSize(const StereoCalibration& calibration, cv::Size image_size) {
  if (calibration.image_size == image_size) return;
  const auto text = [](cv::Size s) {
    return std::to_string(s.width) + "x" + std::to_string(s.height);
  };
  throw std::runtime_error("the calibration was made for " + text(calibration.image_size) +
                           " images but the images are " + text(image_size) +
                           " (calibrate this camera at this resolution)");
}

}  // namespace teleop::vision

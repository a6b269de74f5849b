// Fuzzes the calibration loader (vision/stereo_calibration.cpp). Byte 0 picks the way in:
// LoadCalibrationFromString, or LoadCalibration of a scratch file named .yml/.xml/.json.
// A calibration that loads must serialize (byte 0 / 4 % 3: YAML, XML or JSON) and load
// again unchanged in shape, and pass CheckImageSize with its own size.
#include <cstdio>
#include <cstdlib>
#include <stdexcept>

#include "tests/fuzz/fuzz_support.h"
#include "vision/stereo_calibration.h"

namespace {

[[noreturn]] void Fail(const std::string& what) {
  fprintf(stderr, "calibration: %s\n", what.c_str());
  abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  const std::string text(reinterpret_cast<const char*>(data + 1), size - 1);
  static const char* kExtensions[] = {".yml", ".xml", ".json"};
  teleop::vision::StereoCalibration calibration;
  try {
    if (data[0] % 4 == 0) {
      calibration = teleop::vision::LoadCalibrationFromString(text, "fuzz");
    } else {
      const std::string path = teleop::fuzz::WriteScratchFile(
          std::string("calibration") + kExtensions[data[0] % 4 - 1], text);
      calibration = teleop::vision::LoadCalibration(path);
    }
  } catch (const std::runtime_error&) {
    return 0;  // refused with a message: fine
  }
  teleop::vision::CheckImageSize(calibration, calibration.image_size);
  static const char* kFormats[] = {"yaml", "xml", "json"};
  {
    const char* format = kFormats[(data[0] / 4) % 3];
    std::string saved;
    try {
      saved = teleop::vision::CalibrationToString(calibration, format);
    } catch (const std::exception& e) {
      Fail(std::string("a loaded calibration does not serialize as ") + format + ": " + e.what());
    }
    try {
      const auto again = teleop::vision::LoadCalibrationFromString(saved, "round trip");
      if (again.image_size != calibration.image_size || again.D1.cols != calibration.D1.cols ||
          again.D2.cols != calibration.D2.cols) {
        Fail(std::string("round trip through ") + format + " changed the calibration");
      }
    } catch (const std::runtime_error& e) {
      Fail(std::string("a saved calibration (") + format + ") does not load: " + e.what());
    }
  }
  return 0;
}

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "vision/image_folder_source.h"
#include "vision/stereo_frame.h"
#include "vision/synthetic_rig.h"
#include "vision/synthetic_source.h"
#include "vision/video_source.h"

namespace teleop::vision {

namespace {

constexpr const char* kValidForms =
    "valid sources: synthetic[:SCENARIO[@WxH][?skew_ms=S&exposure_ms=E]], images:DIR, "
    "video:LEFT,RIGHT, "
    "cameras:L,R[@WxH[@FPS]][?format=mjpeg|yuyv|device], sbs:DEV[@WxH[@FPS]][?format=...] (L, "
    "R, DEV: a device index or a /dev/videoN path)";

[[noreturn]] void Bad(const std::string& spec, const std::string& why) {
  throw std::invalid_argument("bad source '" + spec + "': " + why + "; " + kValidForms);
}

std::vector<std::string> Split(const std::string& text, char separator) {
  std::vector<std::string> parts;
  size_t start = 0;
  while (true) {
    const size_t at = text.find(separator, start);
    parts.push_back(text.substr(start, at == std::string::npos ? std::string::npos : at - start));
    if (at == std::string::npos) return parts;
    start = at + 1;
  }
}

/// Parses the "?format=F" query of a live device spec.
CaptureFormat ParseFormat(const std::string& spec, const std::string& query) {
  const std::string key = "format=";
  if (query.rfind(key, 0) != 0) Bad(spec, "unknown option '" + query + "' (camera option: format)");
  const std::string value = query.substr(key.size());
  if (value == "mjpeg") return CaptureFormat::kMjpeg;
  if (value == "yuyv") return CaptureFormat::kYuyv;
  if (value == "device") return CaptureFormat::kDevice;
  Bad(spec, "unknown format '" + value + "' (formats: mjpeg, yuyv, device)");
}

/// Splits "BODY@WxH@FPS?format=F" into BODY and capture options.
std::string ParseCaptureSuffix(const std::string& spec, const std::string& rest,
                               CaptureOptions& options) {
  const size_t question = rest.find('?');
  if (question != std::string::npos) options.format = ParseFormat(spec, rest.substr(question + 1));
  const std::vector<std::string> parts = Split(rest.substr(0, question), '@');
  if (parts.size() > 3) Bad(spec, "too many '@' options");
  if (parts.size() >= 2) {
    try {
      const cv::Size size = ParseImageSize(parts[1]);
      options.width = size.width;
      options.height = size.height;
    } catch (const std::invalid_argument& e) {
      Bad(spec, e.what());
    }
  }
  if (parts.size() == 3) {
    size_t used = 0;
    try {
      options.fps = std::stod(parts[2], &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != parts[2].size() || options.fps <= 0 || options.fps > 1000)
      Bad(spec, "bad frame rate '" + parts[2] + "'");
  }
  return parts[0];
}

/// Parses "skew_ms=S&exposure_ms=E" (either, any order) of a synthetic spec.
SyntheticTiming ParseTiming(const std::string& spec, const std::string& query) {
  SyntheticTiming timing;
  for (const std::string& option : Split(query, '&')) {
    const size_t equals = option.find('=');
    const std::string key = option.substr(0, equals);
    const std::string value = equals == std::string::npos ? "" : option.substr(equals + 1);
    size_t used = 0;
    double ms = 0.0;
    try {
      ms = std::stod(value, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (value.empty() || used != value.size() || !std::isfinite(ms))
      Bad(spec, "option '" + option + "' needs a number of milliseconds");
    if (key == "skew_ms") {
      timing.skew_s = ms * 1e-3;
    } else if (key == "exposure_ms") {
      timing.exposure_s = ms * 1e-3;
      if (ms < 0) Bad(spec, "exposure_ms must be at least 0");
    } else {
      Bad(spec, "unknown option '" + key + "' (synthetic options: skew_ms, exposure_ms)");
    }
  }
  return timing;
}

}  // namespace

std::unique_ptr<FrameSource> OpenSource(const std::string& spec, bool loop) {
  const size_t colon = spec.find(':');
  const std::string kind = spec.substr(0, colon);
  const std::string rest = colon == std::string::npos ? "" : spec.substr(colon + 1);
  if (kind == "synthetic") {
    if (colon != std::string::npos && rest.empty()) Bad(spec, "missing scenario after ':'");
    const size_t question = rest.find('?');
    const SyntheticTiming timing = question == std::string::npos
                                       ? SyntheticTiming{}
                                       : ParseTiming(spec, rest.substr(question + 1));
    const std::string body = rest.substr(0, question);
    if (colon != std::string::npos && body.empty()) Bad(spec, "missing scenario after ':'");
    const std::vector<std::string> parts = Split(body.empty() ? "demo" : body, '@');
    if (parts.size() > 2) Bad(spec, "too many '@' options");
    cv::Size size(kSyntheticWidth, kSyntheticHeight);
    if (parts.size() == 2) {
      try {
        size = ParseImageSize(parts[1]);
      } catch (const std::invalid_argument& e) {
        Bad(spec, e.what());
      }
    }
    try {
      return std::make_unique<SyntheticSource>(parts[0], loop, size, SyntheticRenderOptions{},
                                               timing);
    } catch (const std::invalid_argument& e) {
      Bad(spec, e.what());
    }
  }
  if (colon == std::string::npos || rest.empty()) Bad(spec, "missing ':' and argument");
  if (kind == "images") return std::make_unique<ImageFolderSource>(rest, loop);
  if (kind == "video") {
    const std::vector<std::string> files = Split(rest, ',');
    if (files.size() != 2 || files[0].empty() || files[1].empty())
      Bad(spec, "video: needs two files LEFT,RIGHT");
    return std::make_unique<VideoPairSource>(files[0], files[1], loop);
  }
  if (kind == "cameras" || kind == "sbs") {
    CaptureOptions options;
    const std::string body = ParseCaptureSuffix(spec, rest, options);
    const std::vector<std::string> devices = Split(body, ',');
    const size_t wanted = kind == "sbs" ? 1 : 2;
    for (const std::string& d : devices) {
      if (d.empty()) Bad(spec, "empty device name");
    }
    if (devices.size() != wanted)
      Bad(spec, kind == "sbs" ? "sbs: needs one device" : "cameras: needs two devices L,R");
    return std::make_unique<CameraSource>(devices, kind == "sbs", options);
  }
  Bad(spec, "unknown source kind '" + kind + "'");
}

}  // namespace teleop::vision

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <iostream>
#include <numbers>
#include <opencv2/aruco.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/utility.hpp>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "common/data_paths.h"
#include "common/progress.h"
#include "server/app/config.h"
#include "server/app/pipeline.h"
#include "server/bench/bench.h"
#include "vision/marker_drawing.h"
#include "vision/stereo_frame.h"

namespace teleop::server::bench {
namespace {

namespace tv = teleop::vision;

constexpr int kRuns = 500;
constexpr int kArucoRuns = 40;
constexpr int kSyntheticPipelineFrames = 390;
constexpr int64_t kFramePeriodNs = 1'000'000'000 / 60;

struct Timing {
  double median_ms = 0.0, p99_ms = 0.0;
};

// `runs` calls of fn(i), each timed alone; progress on a terminal, outside the timed span.
template <typename Fn>
Timing Time(const std::string& label, int runs, Fn&& fn) {
  common::Progress progress("bench " + label, runs, "runs");
  std::vector<double> ms;
  ms.reserve(runs);
  for (int i = 0; i < runs; ++i) {
    const auto start = std::chrono::steady_clock::now();
    fn(i);
    ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
                     .count());
    progress.Step();
  }
  progress.Finish();
  std::sort(ms.begin(), ms.end());
  return {ms[ms.size() / 2], ms[std::min(ms.size() - 1, ms.size() * 99 / 100)]};
}

// A rig like the synthetic one: f = 1000 px at 1280 wide, mild distortion, 0.1 m baseline.
tv::StereoCalibration BenchRig(cv::Size size) {
  const double s = size.width / 1280.0;
  tv::StereoCalibration c;
  c.image_size = size;
  c.M1 = (cv::Mat_<double>(3, 3) << 1000 * s, 0, size.width / 2.0, 0, 1000 * s, size.height / 2.0,
          0, 0, 1);
  c.M2 = c.M1.clone();
  c.D1 = (cv::Mat_<double>(1, 5) << -0.1, 0.02, 0.0, 0.0, 0.0);
  c.D2 = c.D1.clone();
  cv::Rodrigues(cv::Vec3d(0.005, -0.01, 0.002), c.R);
  c.T = (cv::Mat_<double>(3, 1) << -0.1, 0.0, 0.0);
  return c;
}

// Grey wall with a lighting gradient and dark clutter: a black object at the border, a
// black sleeve band, dark blobs on grey, a blob half on a white card.
cv::Mat Background(cv::Size size) {
  cv::Mat image(size, CV_8UC1);
  for (int y = 0; y < size.height; ++y) {
    for (int x = 0; x < size.width; ++x) {
      image.at<uint8_t>(y, x) =
          static_cast<uint8_t>(90 + 60.0 * x / size.width + 20.0 * y / size.height);
    }
  }
  const double s = size.width / 1280.0;
  auto r = [s](double x, double y, double w, double h) {
    return cv::Rect2d(x * s, y * s, w * s, h * s);
  };
  cv::rectangle(image, r(0, 80, 160, 260), cv::Scalar(18), cv::FILLED);
  cv::rectangle(image, r(420, 640, 500, 80), cv::Scalar(22), cv::FILLED);
  cv::circle(image, cv::Point(static_cast<int>(300 * s), static_cast<int>(560 * s)),
             static_cast<int>(18 * s), cv::Scalar(30), cv::FILLED);
  cv::rectangle(image, r(1050, 100, 120, 60), cv::Scalar(40), cv::FILLED);
  cv::rectangle(image, r(1000, 450, 120, 120), cv::Scalar(225), cv::FILLED);
  cv::circle(image, cv::Point(static_cast<int>(1120 * s), static_cast<int>(500 * s)),
             static_cast<int>(20 * s), cv::Scalar(25), cv::FILLED);
  return image;
}

void AddBlurAndNoise(cv::Mat& image, uint64_t seed) {
  cv::GaussianBlur(image, image, {0, 0}, 0.8);
  cv::Mat noise(image.size(), CV_16SC1), sum;
  cv::RNG rng(seed);
  rng.fill(noise, cv::RNG::NORMAL, 0, 4.0);
  cv::add(image, noise, sum, cv::noArray(), CV_16S);
  sum.convertTo(image, CV_8U);
}

// Four fingertip markers (15 mm polygons on 22 mm patches) at ~0.5 m, both cameras.
void DrawFingertips(const tv::StereoCalibration& rig, cv::Mat& left, cv::Mat& right) {
  const std::vector<std::pair<int, cv::Vec3d>> markers = {{3, {-0.06, 0.02, 0.49}},
                                                          {4, {-0.01, -0.04, 0.50}},
                                                          {5, {0.03, -0.045, 0.51}},
                                                          {6, {0.07, -0.03, 0.50}}};
  cv::Mat right_rvec;
  cv::Rodrigues(rig.R, right_rvec);
  const cv::Mat zero = cv::Mat::zeros(3, 1, CV_64F);
  for (const auto& marker : markers) {
    const int edges = marker.first;
    const cv::Vec3d centre =
        marker.second;  // a plain variable: clang-14 lambdas cannot capture bindings
    auto ring = [&](double radius, int count, double phase) {
      std::vector<cv::Point3d> points;
      for (int i = 0; i < count; ++i) {
        const double a = phase + 2.0 * std::numbers::pi * i / count;
        points.emplace_back(centre[0] + radius * std::cos(a), centre[1] + radius * std::sin(a),
                            centre[2]);
      }
      return points;
    };
    for (int camera = 0; camera < 2; ++camera) {
      std::vector<cv::Point2d> polygon, patch;
      const cv::Mat& M = camera == 0 ? rig.M1 : rig.M2;
      const cv::Mat& D = camera == 0 ? rig.D1 : rig.D2;
      const cv::Mat rvec = camera == 0 ? zero : right_rvec, tvec = camera == 0 ? zero : rig.T;
      cv::projectPoints(ring(0.0075, edges, 0.4 * edges), rvec, tvec, M, D, polygon);
      cv::projectPoints(ring(0.011, 96, 0.0), rvec, tvec, M, D, patch);
      tv::DrawMarker(camera == 0 ? left : right, polygon, patch);
    }
  }
}

// The pipeline `serve` builds (the default hand and configuration), calibrated with `rig`.
std::unique_ptr<app::Pipeline> ServePipeline(const tv::StereoCalibration& rig) {
  return app::Pipeline::Create(common::DefaultUrdfPath().string(), rig, app::DefaultConfig());
}

int DetectedTips(const std::vector<tv::FingertipObservation>& tips) {
  return static_cast<int>(
      std::count_if(tips.begin(), tips.end(), [](const auto& t) { return t.detected; }));
}

// On a drawn pair, the calls `serve` makes per frame: Pipeline::Track (the vision step:
// detect L + detect R + match + triangulate) as `stereo_WxH`, and the whole
// Pipeline::Process (vision + palm frame + mapping + IK, after initializing on the pair)
// as `pipeline_WxH`.
void BenchOurs(cv::Size size, nlohmann::json& figures) {
  const std::string wxh = std::to_string(size.width) + "x" + std::to_string(size.height);
  const std::string key = "stereo_" + wxh, whole = "pipeline_" + wxh;
  const tv::StereoCalibration rig = BenchRig(size);
  tv::StereoFrame frame;
  frame.left = Background(size);
  frame.right = Background(size);
  DrawFingertips(rig, frame.left, frame.right);
  AddBlurAndNoise(frame.left, 1);
  AddBlurAndNoise(frame.right, 2);
  const std::unique_ptr<app::Pipeline> pipeline = ServePipeline(rig);
  tv::StereoTracker tracker(rig);
  const int detected = DetectedTips(tracker.Process(frame.left, frame.right).fingertips);
  const Timing t = Time(key, kRuns, [&](int) { tracker.Process(frame.left, frame.right); });
  std::cerr << "  vision " << key << " (full frame): " << detected << "/4 fingertips, median "
            << t.median_ms << " ms, p99 " << t.p99_ms << " ms\n";
  figures[key + "_ms_median"] = t.median_ms;
  figures[key + "_ms_p99"] = t.p99_ms;
  figures[key + "_fingertips_detected"] = detected;
  // The same pair as a sequence (stamps 1/60 s apart): predicted windows, with the
  // full-frame pass every WindowOptions::full_frame_every frames inside the figures.
  const std::string tracked = "stereo_tracked_" + wxh;
  int64_t stamp = 0;
  int tracked_detected = 4, full_passes = 0;
  const Timing w = Time(tracked, kRuns, [&](int) {
    frame.stamp_ns = stamp += kFramePeriodNs;
    tracked_detected = std::min(tracked_detected, DetectedTips(tracker.Process(frame).fingertips));
    full_passes += tracker.left_search().full_frame() ? 1 : 0;
  });
  std::cerr << "  vision " << tracked << " (predicted windows): " << tracked_detected
            << "/4 fingertips in every frame, " << full_passes << " full-frame passes in " << kRuns
            << ", median " << w.median_ms << " ms, p99 " << w.p99_ms << " ms\n";
  figures[tracked + "_ms_median"] = w.median_ms;
  figures[tracked + "_ms_p99"] = w.p99_ms;
  figures[tracked + "_fingertips_detected"] = tracked_detected;
  figures[tracked + "_full_frame_passes"] = full_passes;
  frame.stamp_ns = 0;

  int64_t index = 0;
  auto next = [&] {
    frame.index = index;
    frame.stamp_ns = index++ * kFramePeriodNs;
  };
  pipeline->StartInitialization();
  for (int i = 0; i < 120 && !pipeline->mapper().last().hand.initialized; ++i) {
    next();
    pipeline->Process(frame);
  }
  const bool initialized = pipeline->mapper().last().hand.initialized;
  const Timing p = Time(whole, kRuns, [&](int) {
    next();
    pipeline->Process(frame);
  });
  std::cerr << "  pipeline " << whole << " (Pipeline::Process, " << (initialized ? "" : "not ")
            << "initialized): median " << p.median_ms << " ms, p99 " << p.p99_ms << " ms\n";
  figures[whole + "_ms_median"] = p.median_ms;
  figures[whole + "_ms_p99"] = p.p99_ms;
  figures[whole + "_initialized"] = initialized;
}

// OpenCV's ArUco detector (default parameters) on a same-size pair with 4 DICT_4X4_50 markers.
double BenchAruco(cv::Size size, int* found) {
  const auto dictionary = cv::aruco::getPredefinedDictionary(cv::aruco::DICT_4X4_50);
  const auto parameters = cv::aruco::DetectorParameters::create();
  cv::Mat images[2] = {Background(size), Background(size)};
  const int side = size.width / 20;  // 64 px at 1280: about a fingertip marker with its patch
  for (int camera = 0; camera < 2; ++camera) {
    for (int id = 0; id < 4; ++id) {
      cv::Mat marker;
      cv::aruco::drawMarker(dictionary, id, side, marker, 1);
      const int x = size.width * (35 + 8 * id) / 100 - camera * side,
                y = size.height * (40 + 5 * (id % 2)) / 100;
      cv::rectangle(images[camera],
                    cv::Rect(x - side / 4, y - side / 4, side * 3 / 2, side * 3 / 2),
                    cv::Scalar(230), cv::FILLED);
      marker.copyTo(images[camera](cv::Rect(x, y, side, side)));
    }
    AddBlurAndNoise(images[camera], 3 + camera);
  }
  std::vector<std::vector<cv::Point2f>> corners;
  std::vector<int> ids;
  *found = 0;
  for (const cv::Mat& image : images) {
    cv::aruco::detectMarkers(image, dictionary, corners, ids, parameters);
    *found += static_cast<int>(ids.size());
  }
  return Time("aruco_" + std::to_string(size.width) + "x" + std::to_string(size.height), kArucoRuns,
              [&](int) {
                for (const cv::Mat& image : images)
                  cv::aruco::detectMarkers(image, dictionary, corners, ids, parameters);
              })
      .median_ms;
}

// Frames of `synthetic:demo` (serve's default source: its renderer and exact rig):
// Pipeline::Track on 20 frames spread over the demo, and Pipeline::Process over the demo
// played in order from its start, as serve plays it (initializing at frame 0). Rendering
// is not timed.
void BenchSynthetic(nlohmann::json& figures) {
  figures["stereo_synthetic_1280x720_ms_median"] = nullptr;
  figures["pipeline_synthetic_1280x720_ms_median"] = nullptr;
  figures["pipeline_synthetic_1280x720_ms_p99"] = nullptr;
  try {
    auto source = tv::OpenSource("synthetic:demo", true);
    const auto rig = source->known_calibration();
    if (!rig) return;
    const std::unique_ptr<app::Pipeline> pipeline = ServePipeline(*rig);
    std::vector<tv::StereoFrame> frames;
    {
      common::Progress progress("bench pipeline_synthetic", kSyntheticPipelineFrames, "frames");
      std::vector<double> ms;
      pipeline->StartInitialization();
      tv::StereoFrame frame;
      for (int i = 0;
           i < kSyntheticPipelineFrames && source->Next(frame) == tv::FrameStatus::kFrame; ++i) {
        if (i % 20 == 0) frames.push_back(frame);
        const auto start = std::chrono::steady_clock::now();
        pipeline->Process(frame);
        ms.push_back(
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
                .count());
        frame = tv::StereoFrame{};
        progress.Step();
      }
      progress.Finish();
      if (ms.empty()) return;
      std::sort(ms.begin(), ms.end());
      const double median = ms[ms.size() / 2],
                   p99 = ms[std::min(ms.size() - 1, ms.size() * 99 / 100)];
      const bool initialized = pipeline->mapper().last().hand.initialized;
      figures["pipeline_synthetic_1280x720_ms_median"] = median;
      figures["pipeline_synthetic_1280x720_ms_p99"] = p99;
      figures["pipeline_synthetic_1280x720_initialized"] = initialized;
      std::cerr << "  pipeline synthetic:demo (Pipeline::Process, " << ms.size()
                << " frames in order, " << (initialized ? "" : "not ") << "initialized): median "
                << median << " ms, p99 " << p99 << " ms\n";
    }
    const Timing t =
        Time("stereo_synthetic", kRuns, [&](int i) { pipeline->Track(frames[i % frames.size()]); });
    figures["stereo_synthetic_1280x720_ms_median"] = t.median_ms;
    std::cerr << "  vision synthetic:demo (Pipeline::Track, " << frames.size()
              << " frames): median " << t.median_ms << " ms\n";
  } catch (const std::exception& e) {
    std::cerr << "  vision synthetic source unavailable: " << e.what() << "\n";
  }
}

}  // namespace

nlohmann::json BenchVision() {
  const int threads = cv::getNumThreads();
  cv::setNumThreads(1);  // one core, for us and for ArUco
  nlohmann::json figures;
  figures["vision_timed_calls"] = {
      {"stereo_*",
       "vision::StereoTracker::Process(left, right): detect L + detect R + match + "
       "triangulate, full frame"},
      {"stereo_tracked_*",
       "vision::StereoTracker::Process(frame) with its default WindowOptions: the same "
       "pair as a 60 Hz sequence, searched in predicted windows with a full-frame "
       "pass every 30 frames"},
      {"pipeline_*",
       "server::app::Pipeline::Process, serve's per-frame call (vision + palm frame + mapping + "
       "IK)"},
      {"aruco_*", "cv::aruco::detectMarkers on both images of the pair"}};
  BenchOurs({640, 480}, figures);
  BenchOurs({1280, 720}, figures);
  BenchOurs({1920, 1080}, figures);
  const double tracked_hd = figures["stereo_tracked_1920x1080_ms_median"].get<double>();
  const double full_vga = figures["stereo_640x480_ms_median"].get<double>();
  figures["tracked_1920x1080_over_full_640x480"] = tracked_hd / full_vga;
  figures["tracked_target_met"] = tracked_hd <= full_vga;
  std::cerr << "  vision tracked 1920x1080 / full-frame 640x480: " << tracked_hd / full_vga << "\n";
  int found = 0;
  const double aruco = BenchAruco({1280, 720}, &found);
  std::cerr << "  vision aruco 1280x720 pair: " << found << "/8 markers, median " << aruco
            << " ms\n";
  figures["aruco_1280x720_ms_median"] = aruco;
  figures["aruco_1280x720_markers_found"] = found;
  figures["speedup_vs_aruco_1280x720"] = aruco / figures["stereo_1280x720_ms_median"].get<double>();
  BenchSynthetic(figures);
  cv::setNumThreads(threads);
  return figures;
}

}  // namespace teleop::server::bench

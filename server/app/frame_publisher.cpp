#include "server/app/frame_publisher.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <utility>

#include "server/app/camera_info.h"

namespace teleop::server::app {

FramePublisher::FramePublisher(Publisher& publisher, CameraStreamOptions cameras)
    : publisher_(publisher),
      cameras_(cameras),
      last_camera_(Clock::now()),
      last_stats_(last_camera_),
      window_start_(last_camera_) {}

void FramePublisher::PublishResult(const FrameResult& result, nlohmann::json source,
                                   const std::vector<vision::FingerMarker>& markers,
                                   nlohmann::json robot) {
  last_stamp_ns_ = result.stamp_ns;
  MapToEpoch(result.stamp_ns);
  last_joint_state_ = JointStatesMsg(result, false, epoch_offset_ns_);
  last_status_ = StatusMsg(result);
  last_status_["source"] = std::move(source);
  if (!robot.is_null()) last_status_["robot"] = std::move(robot);
  std::vector<Publisher::Message> messages = {{"/hand/joint_states", last_joint_state_},
                                              {"/status", last_status_},
                                              {"/scene", FrameSceneMsg(result)}};
  if (publisher_.HasSubscribers("/tf"))
    messages.push_back({"/tf", TfMsg(result, epoch_offset_ns_)});
  if (publisher_.HasSubscribers("/hand/fingertips"))
    messages.push_back({"/hand/fingertips", FingertipMarkersMsg(result, epoch_offset_ns_)});
  if (!result.from_tick) messages.push_back({"/vision/markers", MarkersMsg(result, markers)});
  publisher_.PublishFrame(messages, result.stamp_ns);  // each client gets them in one write
}

int64_t FramePublisher::MapToEpoch(int64_t stamp_ns) {
  if (last_epoch_ns_ < 0) {
    const auto wall = std::chrono::system_clock::now().time_since_epoch();
    epoch_offset_ns_ =
        std::chrono::duration_cast<std::chrono::nanoseconds>(wall).count() - stamp_ns;
  } else if (stamp_ns + epoch_offset_ns_ < last_epoch_ns_) {
    epoch_offset_ns_ = last_epoch_ns_ - stamp_ns;
  }
  last_epoch_ns_ = std::max(last_epoch_ns_, stamp_ns + epoch_offset_ns_);
  return stamp_ns + epoch_offset_ns_;
}

void FramePublisher::CountFrame(const vision::StereoFrame& frame, const FrameResult& result) {
  ++window_frames_;
  last_timings_ = TimingsJson(result.timings);
  for (const auto& [key, value] : last_timings_.items()) {
    const std::string stage = key.ends_with("_us") ? key.substr(0, key.size() - 3) : key;
    auto it = stage_latency_.find(stage);
    if (it == stage_latency_.end())
      it = stage_latency_.emplace(stage, Histogram(StageLatencyBucketsSeconds())).first;
    it->second.Observe(value.get<double>() * 1e-6);
  }
  if (!frame.truth) return;
  for (const auto& tip : result.fingertips) {
    const auto truth = frame.truth->find(tip.finger);
    if (!tip.detected || truth == frame.truth->end()) continue;
    double squared = 0.0;
    for (int axis = 0; axis < 3; ++axis) {
      const double d = tip.position_m[axis] - truth->second[axis];
      squared += d * d;
    }
    const double error_m = std::sqrt(squared);
    truth_error_sum_m_ += error_m;
    truth_error_max_m_ = std::max(truth_error_max_m_, error_m);
    truth_error_.Observe(error_m);
    ++truth_error_samples_;
  }
}

void FramePublisher::PublishCameras(const vision::StereoFrame& frame, cv::Size board,
                                    const vision::StereoCalibration* calibration) {
  board_preview_.Offer(frame, board, publisher_);
  const auto now = Clock::now();
  if (cameras_.rate_hz <= 0 ||
      now - last_camera_ < std::chrono::duration<double>(1.0 / cameras_.rate_hz)) {
    return;
  }
  for (const auto& [camera, image] :
       {std::pair<std::string, const cv::Mat*>{"left", &frame.left},
        std::pair<std::string, const cv::Mat*>{"right", &frame.right}}) {
    const std::string ros_topic = "/camera/" + camera + "/image_raw/compressed";
    const std::string info_topic = "/camera/" + camera + "/camera_info";
    const bool page = publisher_.HasSubscribers("/camera/" + camera);
    const bool ros = publisher_.HasSubscribers(ros_topic);
    if (image->empty()) continue;
    const double scale = std::min(1.0, static_cast<double>(cameras_.width_px) / image->cols);
    if (calibration && calibration->image_size == image->size() &&
        publisher_.HasSubscribers(info_topic)) {
      publisher_.Publish(
          info_topic, CameraInfoMsg(*calibration, camera, scale, frame.stamp_ns + epoch_offset_ns_),
          frame.stamp_ns);
    }
    if (!page && !ros) continue;
    cv::Mat small;
    cv::resize(*image, small, cv::Size(), scale, scale, cv::INTER_AREA);
    std::vector<unsigned char> jpeg;
    cv::imencode(".jpg", small, jpeg, {cv::IMWRITE_JPEG_QUALITY, 75});
    const std::string bytes(jpeg.begin(), jpeg.end());
    if (page) publisher_.PublishImage(camera, bytes, frame.stamp_ns);
    if (ros) {
      publisher_.Publish(ros_topic,
                         CompressedImageMsg(bytes, frame.stamp_ns + epoch_offset_ns_,
                                            "camera_" + camera + "_optical_frame"),
                         frame.stamp_ns);
    }
  }
  last_camera_ = now;
}

bool FramePublisher::StatsDue(Clock::time_point now) const {
  return now - last_stats_ >= std::chrono::seconds(1);
}

nlohmann::json FramePublisher::WindowJson() const {
  nlohmann::json window = {{"fps", fps_}, {"timings_us", last_timings_}};
  if (truth_error_samples_ > 0) {
    window["truth_error_mm"] = {{"mean", 1000.0 * truth_error_sum_m_ / truth_error_samples_},
                                {"max", 1000.0 * truth_error_max_m_},
                                {"samples", truth_error_samples_}};
  }
  return window;
}

nlohmann::json FramePublisher::HistogramsJson() const {
  nlohmann::json stages = nlohmann::json::object();
  for (const auto& [stage, histogram] : stage_latency_) stages[stage] = histogram.Json();
  return {{"stage_latency_seconds", std::move(stages)},
          {"truth_error_meters", truth_error_.Json()}};
}

void FramePublisher::PublishStats(nlohmann::json stats) {
  const auto now = Clock::now();
  const double seconds = std::chrono::duration<double>(now - window_start_).count();
  if (seconds > 0) fps_ = window_frames_ / seconds;
  window_frames_ = 0;
  window_start_ = last_stats_ = now;
  stats.update(WindowJson());
  nlohmann::json network = publisher_.NetworkStats();
  nlohmann::json clients = nlohmann::json::array();
  for (const auto& one : network["per_client"]) {
    clients.push_back({{"id", one["id"]},
                       {"role", one["role"]},
                       {"drops", one["drops"]},
                       {"queued", one["queued"]}});
  }
  network["per_client"] = std::move(clients);
  stats["network"] = std::move(network);
  publisher_.Publish("/stats", stats, last_stamp_ns_);
  truth_error_sum_m_ = truth_error_max_m_ = 0.0;
  truth_error_samples_ = 0;
}

}  // namespace teleop::server::app

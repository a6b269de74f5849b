#include "server/app/board_preview.h"

#include <algorithm>
#include <opencv2/imgproc.hpp>

#include "vision/calibration.h"

namespace teleop::server::app {

PreviewImage ReducePreviewImage(const cv::Mat& image, int max_width_px) {
  PreviewImage out;
  out.full_size = image.size();
  if (image.empty() || image.depth() != CV_8U || (image.channels() != 1 && image.channels() != 3))
    return out;
  cv::Mat grey;
  if (image.channels() == 3)
    cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  else
    grey = image;
  out.scale = std::min(1.0, static_cast<double>(std::max(16, max_width_px)) / image.cols);
  if (out.scale < 1.0)
    cv::resize(grey, out.grey, cv::Size(), out.scale, out.scale, cv::INTER_AREA);
  else
    out.grey = grey.clone();
  // The stored scale is the exact ratio of the sizes (resize rounds them).
  out.scale = static_cast<double>(out.grey.cols) / image.cols;
  return out;
}

nlohmann::json DetectPreviewBoard(const PreviewImage& image, cv::Size board) {
  nlohmann::json corners = nlohmann::json::array();
  std::optional<vision::BoardObservation> found;
  if (!image.grey.empty()) found = vision::DetectBoard(image.grey, board, true);
  if (found) {
    // Pixel centres at integer coordinates in both images.
    for (const cv::Point2f& p : found->corners) {
      corners.push_back({(p.x + 0.5) / image.scale - 0.5, (p.y + 0.5) / image.scale - 0.5});
    }
  }
  return {{"found", found.has_value()},
          {"corners", std::move(corners)},
          {"image_size", {image.full_size.width, image.full_size.height}}};
}

nlohmann::json BoardPreviewMsg(const PreviewImage& left, const PreviewImage& right, cv::Size board,
                               int64_t stamp_ns) {
  const auto start = std::chrono::steady_clock::now();
  nlohmann::json msg = {{"left", DetectPreviewBoard(left, board)},
                        {"right", DetectPreviewBoard(right, board)},
                        {"board", {board.width, board.height}},
                        {"stamp_ns", stamp_ns}};
  msg["detect_ms"] =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  return msg;
}

BoardPreview::BoardPreview(BoardPreviewOptions options) : options_(options) {
  thread_ = std::thread([this] { Work(); });
}

BoardPreview::~BoardPreview() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  thread_.join();
}

void BoardPreview::Offer(const vision::StereoFrame& frame, cv::Size board, Publisher& publisher) {
  if (!publisher.HasSubscribers(kBoardTopic)) return;
  std::optional<nlohmann::json> done;
  int64_t done_stamp = 0;
  bool start = false;
  const auto now = std::chrono::steady_clock::now();
  {
    std::lock_guard lock(mutex_);
    done.swap(result_);
    done_stamp = result_stamp_ns_;
    const auto period = std::chrono::duration<double>(1.0 / std::max(0.1, options_.rate_hz));
    if (!busy_ && now - last_start_ >= period) {
      busy_ = true;
      last_start_ = now;
      start = true;
    }
  }
  if (done) publisher.Publish(kBoardTopic, *done, done_stamp);
  if (!start) return;
  // Only the reduction runs here (the frame buffer is reused by the next frame).
  PreviewImage left = ReducePreviewImage(frame.left, options_.max_width_px);
  PreviewImage right = ReducePreviewImage(frame.right, options_.max_width_px);
  const double reduce_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - now).count();
  {
    std::lock_guard lock(mutex_);
    left_ = std::move(left);
    right_ = std::move(right);
    board_ = board;
    stamp_ns_ = frame.stamp_ns;
    reduce_ms_ = reduce_ms;
  }
  wake_.notify_all();
}

uint64_t BoardPreview::detections() const {
  std::lock_guard lock(mutex_);
  return detections_;
}

void BoardPreview::Work() {
  std::unique_lock lock(mutex_);
  while (true) {
    wake_.wait(lock, [this] { return stop_ || (left_ && right_); });
    if (stop_) return;
    PreviewImage left = std::move(*left_), right = std::move(*right_);
    left_.reset();
    right_.reset();
    const cv::Size board = board_;
    const int64_t stamp = stamp_ns_;
    const double reduce_ms = reduce_ms_;
    lock.unlock();
    nlohmann::json msg = BoardPreviewMsg(left, right, board, stamp);
    msg["reduce_ms"] = reduce_ms;  // what the frame loop spent on this pair
    lock.lock();
    result_ = std::move(msg);
    result_stamp_ns_ = stamp;
    ++detections_;
    busy_ = false;
  }
}

}  // namespace teleop::server::app

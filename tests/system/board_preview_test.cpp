// Live board detection for the calibration wizard (server/board_preview.h) on boards
// rendered by the synthetic calibration scenario, and its publication on the hub.
#include "server/app/board_preview.h"

#include <gtest/gtest.h>

#include <thread>

#include "server/net/http_server.h"
#include "tests/support/http_client_test.h"
#include "tests/support/wait.h"
#include "vision/calibration.h"
#include "vision/synthetic_source.h"
#include "vision/synthetic_world.h"

namespace teleop::server {
namespace {

using namespace app;  // NOLINT: the system tests drive the application behind the network
using namespace net;  // NOLINT

vision::StereoFrame Rendered(const std::string& scenario, int64_t index) {
  vision::SyntheticSource source(scenario, false);
  vision::StereoFrame frame;
  source.Render(index, frame);
  return frame;
}

/// Largest distance between preview corners and full-resolution corners (either order).
double WorstCornerError(const nlohmann::json& corners, const std::vector<cv::Point2f>& full) {
  double forward = 0.0, backward = 0.0;
  const size_t n = full.size();
  for (size_t i = 0; i < n; ++i) {
    const cv::Point2d p(corners[i][0].get<double>(), corners[i][1].get<double>());
    forward = std::max(forward, cv::norm(p - cv::Point2d(full[i])));
    backward = std::max(backward, cv::norm(p - cv::Point2d(full[n - 1 - i])));
  }
  return std::min(forward, backward);
}

TEST(BoardPreview, ReducesWideImagesToGreyAtMostMaxWidth) {
  const cv::Mat colour(720, 1280, CV_8UC3, cv::Scalar(10, 200, 30));
  const PreviewImage reduced = ReducePreviewImage(colour, 640);
  EXPECT_EQ(reduced.grey.type(), CV_8UC1);
  EXPECT_EQ(reduced.grey.size(), cv::Size(640, 360));
  EXPECT_DOUBLE_EQ(reduced.scale, 0.5);
  EXPECT_EQ(reduced.full_size, cv::Size(1280, 720));
  const PreviewImage small = ReducePreviewImage(cv::Mat(240, 320, CV_8UC1, cv::Scalar(7)), 640);
  EXPECT_EQ(small.grey.size(), cv::Size(320, 240));
  EXPECT_DOUBLE_EQ(small.scale, 1.0);
  EXPECT_TRUE(ReducePreviewImage(cv::Mat(), 640).grey.empty());
  EXPECT_TRUE(ReducePreviewImage(cv::Mat(10, 10, CV_32FC1), 640).grey.empty());
}

TEST(BoardPreview, FindsTheRenderedBoardInBothCamerasInFullResolutionPixels) {
  const vision::StereoFrame frame = Rendered("calibration", vision::SyntheticBoardFrame(3));
  ASSERT_EQ(frame.left.cols, 1280);
  const nlohmann::json msg = BoardPreviewMsg(ReducePreviewImage(frame.left, 640),
                                             ReducePreviewImage(frame.right, 640), {9, 6}, 77);
  EXPECT_EQ(msg["stamp_ns"], 77);
  EXPECT_EQ(msg["board"], nlohmann::json({9, 6}));
  EXPECT_GE(msg["detect_ms"].get<double>(), 0.0);
  for (const char* camera : {"left", "right"}) {
    const nlohmann::json& side = msg[camera];
    ASSERT_TRUE(side["found"].get<bool>()) << camera;
    ASSERT_EQ(side["corners"].size(), 54u) << camera;
    EXPECT_EQ(side["image_size"], nlohmann::json({1280, 720}));
    const cv::Mat& image = std::string(camera) == "left" ? frame.left : frame.right;
    const auto full = vision::DetectBoard(image, {9, 6});
    ASSERT_TRUE(full) << camera;
    // Found at half resolution, mapped back: within a pixel of the full-resolution corners.
    EXPECT_LT(WorstCornerError(side["corners"], full->corners), 1.0) << camera;
  }
}

TEST(BoardPreview, ReportsNoBoardInAHandScenarioOrForAnotherBoardSize) {
  const vision::StereoFrame hand = Rendered("idle", 0);
  const nlohmann::json none = BoardPreviewMsg(ReducePreviewImage(hand.left, 640),
                                              ReducePreviewImage(hand.right, 640), {9, 6}, 1);
  EXPECT_FALSE(none["left"]["found"].get<bool>());
  EXPECT_TRUE(none["left"]["corners"].empty());
  EXPECT_FALSE(none["right"]["found"].get<bool>());
  const vision::StereoFrame board = Rendered("calibration", vision::SyntheticBoardFrame(0));
  const nlohmann::json wrong = DetectPreviewBoard(ReducePreviewImage(board.left, 640), {7, 5});
  EXPECT_FALSE(wrong["found"].get<bool>());
}

TEST(BoardPreview, PublishesOnlyWhileAClientSubscribes) {
  testing::FakeServed served(testing::WithToken("0123456789abcdef0123456789abcdef"));
  Hub* const hub = &served.hub();
  const vision::StereoFrame frame = Rendered("calibration", vision::SyntheticBoardFrame(5));
  BoardPreview preview({20.0, 640});
  testing::WsClient client(served.port(), "/ws");
  ASSERT_TRUE(client.ReadOp("hello"));
  ASSERT_TRUE(testing::WaitFor([&] { return hub->ClientCount() >= 1; }));
  // Not subscribed: nothing is detected.
  for (int i = 0; i < 5; ++i) {
    preview.Offer(frame, {9, 6}, *hub);
    // The stimulus: 60 ms > 1 / rate_hz, so each Offer is due and only the subscription gates it.
    std::this_thread::sleep_for(std::chrono::milliseconds(60));
  }
  EXPECT_EQ(preview.detections(), 0u);
  client.SendJson({{"op", "subscribe"}, {"topic", kBoardTopic}});
  ASSERT_TRUE(client.ReadOp("subscribed"));
  ASSERT_TRUE(hub->HasSubscribers(kBoardTopic));
  // The first Offer queues the pair; once detected, the next Offer publishes it.
  ASSERT_TRUE(testing::WaitFor([&] {
    preview.Offer(frame, {9, 6}, *hub);
    return preview.detections() > 0;
  }));
  preview.Offer(frame, {9, 6}, *hub);
  const auto board =
      client.ReadUntil([](const nlohmann::json& m) { return m.value("topic", "") == kBoardTopic; });
  ASSERT_TRUE(board);
  EXPECT_TRUE((*board)["msg"]["left"]["found"].get<bool>());
  EXPECT_TRUE((*board)["msg"]["right"]["found"].get<bool>());
  EXPECT_EQ((*board)["msg"]["left"]["corners"].size(), 54u);
  EXPECT_EQ((*board)["msg"]["stamp_ns"], frame.stamp_ns);
}

}  // namespace
}  // namespace teleop::server

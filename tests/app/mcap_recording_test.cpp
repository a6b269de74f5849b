#include "server/app/mcap_recording.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <stdexcept>

#include "server/app/recording_publisher.h"

namespace teleop::server::app {
namespace {

namespace fs = std::filesystem;

/// Counts what reaches the network side; `subscribed` is what it has subscribers for.
class CountingPublisher : public Publisher {
 public:
  void Publish(const std::string& topic, const nlohmann::json&, int64_t) override {
    topics.push_back(topic);
  }
  void PublishFrame(const std::vector<Message>& messages, int64_t) override {
    for (const auto& m : messages) topics.push_back(m.topic);
  }
  void PublishImage(const std::string& camera, const std::string&, int64_t) override {
    topics.push_back("/camera/" + camera);
  }
  bool HasSubscribers(const std::string& topic) const override { return topic == subscribed; }
  nlohmann::json NetworkStats() const override { return nlohmann::json::object(); }

  std::vector<std::string> topics;
  std::string subscribed = "/calibration/board";
};

fs::path TempFile(const std::string& name) {
  const fs::path path = fs::temp_directory_path() / (name + "_" + std::to_string(::getpid()));
  fs::remove(path);
  return path;
}

std::string ReadAll(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

TEST(McapRecording, RecordsTableTopicsAndCamerasAndSkipsTheRest) {
  const fs::path path = TempFile("teleop_mcap_recording.mcap");
  {
    McapRecording recording(path.string());
    recording.Write("/status", {{"estop", false}}, 1'700'000'000'000'000'000);
    recording.Write("/no/such/topic", {{"x", 1}}, 1);
    recording.Write("/camera/left", {{"x", 1}}, 1);  // the page's binary topic
    recording.Write("/camera/left/image_raw/compressed", {{"data", "AAAA"}}, 1);
    recording.WriteImage("left", std::string("\xFF\xD8\xFF\xD9", 4), 1'700'000'000'250'000'000);
    EXPECT_EQ(recording.Json()["messages"], 2);
    recording.Close();
    EXPECT_FALSE(recording.writing());
    EXPECT_EQ(recording.Json()["bytes"], fs::file_size(path));
    EXPECT_EQ(recording.Json()["error"], "");
  }
  const std::string bytes = ReadAll(path);
  EXPECT_NE(bytes.find(R"({"estop":false})"), std::string::npos);
  EXPECT_NE(bytes.find("bh4_teleop/msg/Status"), std::string::npos);
  EXPECT_NE(bytes.find("foxglove.CompressedImage"), std::string::npos);
  // base64 of FF D8 FF D9 is "/9j/2Q==", stamped 1700000000 s + 250000000 ns.
  EXPECT_NE(bytes.find(R"("data":"/9j/2Q==")"), std::string::npos);
  EXPECT_NE(bytes.find(R"("timestamp":{"nsec":250000000,"sec":1700000000})"), std::string::npos);
  EXPECT_EQ(bytes.find("AAAA"), std::string::npos);
  EXPECT_THROW(McapRecording again(path.string()), std::runtime_error);  // never overwritten
  fs::remove(path);
}

TEST(RecordingPublisher, ForwardsEverythingAndSubscribesTheRecordedTopics) {
  CountingPublisher network;
  RecordingPublisher tee(network, [] { return int64_t{1'000'000'000'000'000'000}; });
  EXPECT_FALSE(tee.HasSubscribers("/tf"));
  EXPECT_TRUE(tee.HasSubscribers("/calibration/board"));  // the network's answer

  const fs::path path = TempFile("teleop_recording_publisher.mcap");
  McapRecording recording(path.string());
  tee.set_recording(&recording);
  EXPECT_TRUE(tee.HasSubscribers("/tf"));
  EXPECT_TRUE(tee.HasSubscribers("/hand/fingertips"));
  EXPECT_TRUE(tee.HasSubscribers("/camera/right"));
  EXPECT_FALSE(tee.HasSubscribers("/camera/right/image_raw/compressed"));
  EXPECT_FALSE(tee.HasSubscribers("/no/such/topic"));
  network.subscribed = "";
  EXPECT_FALSE(tee.HasSubscribers("/calibration/board"));  // never forced: a costly preview

  tee.PublishFrame({{"/status", {{"estop", true}}}, {"/scene", {{"button", {}}}}}, 5);
  tee.Publish("/stats", {{"fps", 30}}, 6);
  tee.PublishImage("right", "jpeg", 7);
  EXPECT_EQ(network.topics,
            (std::vector<std::string>{"/status", "/scene", "/stats", "/camera/right"}));
  EXPECT_EQ(recording.Json()["messages"], 4);

  tee.set_recording(nullptr);
  tee.Publish("/stats", {{"fps", 30}}, 8);
  EXPECT_EQ(recording.Json()["messages"], 4);
  EXPECT_EQ(network.topics.size(), 5u);
  EXPECT_FALSE(tee.HasSubscribers("/tf"));
  recording.Close();
  fs::remove(path);
}

}  // namespace
}  // namespace teleop::server::app

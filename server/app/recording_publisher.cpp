#include "server/app/recording_publisher.h"

#include <chrono>
#include <utility>

#include "server/api/services.h"

namespace teleop::server::app {

RecordingPublisher::RecordingPublisher(Publisher& inner, std::function<int64_t()> epoch_offset_ns)
    : inner_(inner), epoch_offset_ns_(std::move(epoch_offset_ns)) {}

int64_t RecordingPublisher::EpochNs(int64_t stamp_ns) const {
  const int64_t offset = epoch_offset_ns_ ? epoch_offset_ns_() : 0;
  if (offset != 0) return stamp_ns + offset;
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

void RecordingPublisher::Publish(const std::string& topic, const nlohmann::json& msg,
                                 int64_t stamp_ns) {
  inner_.Publish(topic, msg, stamp_ns);
  if (recording_) recording_->Write(topic, msg, EpochNs(stamp_ns));
}

void RecordingPublisher::PublishFrame(const std::vector<Message>& messages, int64_t stamp_ns) {
  inner_.PublishFrame(messages, stamp_ns);
  if (!recording_) return;
  const int64_t epoch_ns = EpochNs(stamp_ns);
  for (const Message& message : messages) recording_->Write(message.topic, message.msg, epoch_ns);
}

void RecordingPublisher::PublishImage(const std::string& camera, const std::string& jpeg,
                                      int64_t stamp_ns) {
  inner_.PublishImage(camera, jpeg, stamp_ns);
  if (recording_) recording_->WriteImage(camera, jpeg, EpochNs(stamp_ns));
}

bool RecordingPublisher::HasSubscribers(const std::string& topic) const {
  if (recording_ && recording_->writing() && topic != "/calibration/board" &&
      !topic.ends_with("/image_raw/compressed") && FindTopic(topic) != nullptr) {
    return true;
  }
  return inner_.HasSubscribers(topic);
}

}  // namespace teleop::server::app

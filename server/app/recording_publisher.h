#pragma once

#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "server/api/publisher.h"
#include "server/app/mcap_recording.h"

namespace teleop::server::app {

/// A Publisher in front of the network's: everything goes on to it, and while an MCAP
/// recording is set every message also goes into it, stamped on the Unix epoch (capture
/// stamp + epoch_offset_ns()). While recording, every topic of the table counts as
/// subscribed (so /tf, /hand/fingertips and the camera JPEGs are made) but the live board
/// preview and the JSON CompressedImage topics (the cameras are recorded from the JPEGs).
/// Used from the pipeline thread (HasSubscribers and NetworkStats from any, as the inner one).
class RecordingPublisher : public Publisher {
 public:
  /// `inner` (the network) must outlive it; `epoch_offset_ns` gives the offset of the
  /// published stamps (FramePublisher::epoch_offset_ns), 0 before the first frame.
  RecordingPublisher(Publisher& inner, std::function<int64_t()> epoch_offset_ns);

  /// Records into `recording` from now on (nullptr: no longer). Pipeline thread only.
  void set_recording(McapRecording* recording) { recording_ = recording; }

  void Publish(const std::string& topic, const nlohmann::json& msg, int64_t stamp_ns) override;
  void PublishFrame(const std::vector<Message>& messages, int64_t stamp_ns) override;
  void PublishImage(const std::string& camera, const std::string& jpeg, int64_t stamp_ns) override;
  bool HasSubscribers(const std::string& topic) const override;
  nlohmann::json NetworkStats() const override { return inner_.NetworkStats(); }

 private:
  /// `stamp_ns` on the epoch; the wall clock before the first frame.
  int64_t EpochNs(int64_t stamp_ns) const;

  Publisher& inner_;
  std::function<int64_t()> epoch_offset_ns_;
  McapRecording* recording_ = nullptr;
};

}  // namespace teleop::server::app

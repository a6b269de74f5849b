#pragma once

#include <cstdint>
#include <fstream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "server/app/mcap_writer.h"

namespace teleop::server::app {

/// One MCAP recording (McapWriter into a file): the WebSocket's JSON messages on their
/// topics (message encoding "json", the topic table's ROS 2 type as schema name and its
/// JSON schema) and the camera JPEGs as foxglove.CompressedImage on
/// /camera/{left,right}/image_raw/compressed, so Foxglove (and `mcap` / ROS 2 tools that
/// read JSON) open it. Log and publish times are Unix-epoch nanoseconds. A channel is added
/// on a topic's first message. A failed write stops it (the reason kept). Not thread-safe:
/// used from the pipeline thread.
class McapRecording {
 public:
  /// Creates `path` (which must not exist). Throws std::runtime_error naming it.
  explicit McapRecording(const std::string& path);
  ~McapRecording();
  McapRecording(const McapRecording&) = delete;
  McapRecording& operator=(const McapRecording&) = delete;

  /// Writes `msg` of table topic `topic` at `epoch_ns`. Binary topics and the JSON
  /// CompressedImage topics are skipped (WriteImage records the cameras), as are topics not
  /// in the table.
  void Write(const std::string& topic, const nlohmann::json& msg, int64_t epoch_ns);
  /// Writes camera `camera`'s ("left", "right") `jpeg` as a foxglove.CompressedImage
  /// stamped `epoch_ns`, frame_id camera_<camera>_optical_frame.
  void WriteImage(const std::string& camera, const std::string& jpeg, int64_t epoch_ns);
  /// Ends the file (its summary and footer). Idempotent.
  void Close();

  bool writing() const { return !writer_.closed() && error_.empty(); }
  /// {"path","messages","bytes","error"}.
  nlohmann::json Json() const;

 private:
  /// The channel of `topic` with schema `schema_name`, added on first use.
  uint16_t Channel(const std::string& topic, const std::string& schema_name,
                   const std::string& schema);
  void Put(uint16_t channel, int64_t epoch_ns, const std::string& data);

  std::string path_;
  std::ofstream file_;
  McapWriter writer_;
  std::map<std::string, uint16_t> schemas_;   // schema name -> id
  std::map<std::string, uint16_t> channels_;  // topic -> id
  std::string error_;
};

}  // namespace teleop::server::app

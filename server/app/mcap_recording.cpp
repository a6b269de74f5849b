#include "server/app/mcap_recording.h"

#include <algorithm>
#include <filesystem>
#include <stdexcept>

#include "server/api/services.h"
#include "server/app/pipeline.h"

namespace teleop::server::app {

namespace {

using json = nlohmann::json;

std::ofstream OpenNew(const std::string& path) {
  if (std::filesystem::exists(path))
    throw std::runtime_error("record: '" + path + "' exists already");
  std::ofstream file(path, std::ios::out | std::ios::binary | std::ios::trunc);
  if (!file) throw std::runtime_error("record: cannot write '" + path + "'");
  return file;
}

// foxglove.CompressedImage as JSON Schema (the schema Foxglove's Image panel reads).
const std::string& CompressedImageSchema() {
  static const std::string kSchema =
      json{{"title", "foxglove.CompressedImage"},
           {"type", "object"},
           {"properties",
            {{"timestamp",
              {{"type", "object"},
               {"properties", {{"sec", {{"type", "integer"}}}, {"nsec", {{"type", "integer"}}}}}}},
             {"frame_id", {{"type", "string"}}},
             {"data", {{"type", "string"}, {"contentEncoding", "base64"}}},
             {"format", {{"type", "string"}}}}},
           {"required", {"timestamp", "frame_id", "data", "format"}}}
          .dump();
  return kSchema;
}

// A topic's JSON schema from the topic table, titled with its ROS 2 type.
std::string TopicSchema(const TopicSpec& spec) {
  json schema = spec.schema;
  schema["title"] = spec.type;
  return schema.dump();
}

}  // namespace

McapRecording::McapRecording(const std::string& path)
    : path_(path), file_(OpenNew(path)), writer_(file_) {
  if (!file_) error_ = "cannot write '" + path_ + "'";
}

McapRecording::~McapRecording() { Close(); }

uint16_t McapRecording::Channel(const std::string& topic, const std::string& schema_name,
                                const std::string& schema) {
  if (const auto it = channels_.find(topic); it != channels_.end()) return it->second;
  auto schema_it = schemas_.find(schema_name);
  if (schema_it == schemas_.end())
    schema_it =
        schemas_.emplace(schema_name, writer_.AddSchema(schema_name, "jsonschema", schema)).first;
  return channels_[topic] = writer_.AddChannel(schema_it->second, topic, "json");
}

void McapRecording::Put(uint16_t channel, int64_t epoch_ns, const std::string& data) {
  const auto stamp = static_cast<uint64_t>(std::max<int64_t>(epoch_ns, 0));
  writer_.Write(channel, stamp, stamp, data);
  if (!file_) error_ = "writing '" + path_ + "' failed";
}

void McapRecording::Write(const std::string& topic, const json& msg, int64_t epoch_ns) {
  if (!writing()) return;
  const TopicSpec* spec = FindTopic(topic);
  if (spec == nullptr || spec->binary || spec->type.ends_with("CompressedImage")) return;
  const uint16_t channel = Channel(topic, spec->type, TopicSchema(*spec));
  Put(channel, epoch_ns, msg.dump(-1, ' ', false, json::error_handler_t::replace));
}

void McapRecording::WriteImage(const std::string& camera, const std::string& jpeg,
                               int64_t epoch_ns) {
  if (!writing()) return;
  const uint16_t channel = Channel("/camera/" + camera + "/image_raw/compressed",
                                   "foxglove.CompressedImage", CompressedImageSchema());
  const json image = {
      {"timestamp", {{"sec", epoch_ns / 1000000000}, {"nsec", epoch_ns % 1000000000}}},
      {"frame_id", "camera_" + camera + "_optical_frame"},
      {"data", Base64(jpeg)},
      {"format", "jpeg"}};
  Put(channel, epoch_ns, image.dump());
}

void McapRecording::Close() {
  if (writer_.closed()) return;
  writer_.Close();
  file_.close();
  if (!file_ && error_.empty()) error_ = "closing '" + path_ + "' failed";
}

json McapRecording::Json() const {
  return {{"path", path_},
          {"messages", writer_.message_count()},
          {"bytes", writer_.bytes_written()},
          {"error", error_}};
}

}  // namespace teleop::server::app

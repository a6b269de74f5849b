#pragma once

#include <cstdint>
#include <map>
#include <ostream>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace teleop::server::app {

/// CRC-32 (ISO-HDLC: reflected polynomial 0xEDB88320, as zlib and MCAP) of `data`,
/// continuing a CRC `crc` of earlier bytes (0 to start): Crc32("123456789") == 0xCBF43926.
uint32_t Crc32(std::string_view data, uint32_t crc = 0);

/// Writes one MCAP file (mcap.dev/spec, major version 0) to a stream as it goes: magic,
/// Header, then uncompressed Chunks of Schema, Channel and Message records, each Chunk
/// followed by one MessageIndex per channel; Close() adds DataEnd (CRC-32 of every byte
/// before it, magic included), the summary (Schemas, Channels, Statistics, ChunkIndexes),
/// the SummaryOffsets, the Footer (CRC-32 of the summary through the footer's offsets) and
/// the closing magic. A file cut off before Close() still reads back chunk by chunk with a
/// streaming reader. Times are nanoseconds. Not thread-safe.
class McapWriter {
 public:
  /// Writer options: chunks close when their records reach chunk_bytes.
  struct Options {
    std::string profile;                 ///< Header profile ("" : no well-known profile)
    std::string library = "bh4-teleop";  ///< Header library
    size_t chunk_bytes = 1 << 20;        ///< uncompressed records per chunk before it closes
  };

  /// Starts the file on `out` (magic and Header written at once). `out` must outlive it.
  explicit McapWriter(std::ostream& out, Options options);
  explicit McapWriter(std::ostream& out) : McapWriter(out, Options{}) {}

  /// Adds a schema (e.g. name "sensor_msgs/msg/JointState", encoding "jsonschema") and
  /// returns its id (1, 2, ...). Throws std::logic_error after Close().
  uint16_t AddSchema(const std::string& name, const std::string& encoding, std::string_view data);
  /// Adds a channel on `topic` with schema `schema_id` (0: none) and returns its id (1, 2,
  /// ...). Throws std::invalid_argument for an unknown schema, std::logic_error after Close().
  uint16_t AddChannel(uint16_t schema_id, const std::string& topic,
                      const std::string& message_encoding,
                      const std::map<std::string, std::string>& metadata = {});
  /// Writes one message on `channel` (its sequence counts from 0 per channel). Throws
  /// std::invalid_argument for an unknown channel, std::logic_error after Close().
  void Write(uint16_t channel, uint64_t log_time_ns, uint64_t publish_time_ns,
             std::string_view data);
  /// Ends the file (closing chunk, DataEnd, summary, footer, magic). Idempotent.
  void Close();

  bool closed() const { return closed_; }
  /// Messages written so far.
  uint64_t message_count() const { return message_count_; }
  /// Chunks written to the stream so far.
  uint32_t chunk_count() const { return static_cast<uint32_t>(chunk_indexes_.size()); }
  /// Bytes written to the stream so far.
  uint64_t bytes_written() const { return position_; }

 private:
  void Emit(std::string_view bytes);
  void FlushChunk();
  void CheckOpen() const;

  std::ostream& out_;
  Options options_;
  bool closed_ = false;
  uint64_t position_ = 0;
  uint32_t data_crc_ = 0;              // CRC of every byte written before DataEnd
  std::vector<std::string> schemas_;   // the Schema records, in id order
  std::vector<std::string> channels_;  // the Channel records, in id order
  std::vector<uint32_t> sequences_;    // next sequence number per channel (index id - 1)
  std::vector<uint64_t> channel_counts_;
  std::string chunk_;  // the open chunk's records
  uint64_t chunk_start_ns_ = 0, chunk_end_ns_ = 0;
  bool chunk_has_messages_ = false;
  std::map<uint16_t, std::vector<std::pair<uint64_t, uint64_t>>> chunk_index_;  // (time, offset)
  std::vector<std::string> chunk_indexes_;  // ChunkIndex records for the summary
  uint64_t message_count_ = 0;
  uint64_t start_ns_ = 0, end_ns_ = 0;
};

}  // namespace teleop::server::app

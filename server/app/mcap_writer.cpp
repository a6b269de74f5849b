#include "server/app/mcap_writer.h"

#include <algorithm>
#include <array>
#include <stdexcept>

namespace teleop::server::app {

namespace {

constexpr std::string_view kMagic{"\x89MCAP0\r\n", 8};

enum Opcode : uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kChunk = 0x06,
  kMessageIndex = 0x07,
  kChunkIndex = 0x08,
  kStatistics = 0x0B,
  kSummaryOffset = 0x0E,
  kDataEnd = 0x0F,
};

std::array<uint32_t, 256> MakeCrcTable() {
  std::array<uint32_t, 256> table{};
  for (uint32_t i = 0; i < 256; ++i) {
    uint32_t c = i;
    for (int bit = 0; bit < 8; ++bit) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
    table[i] = c;
  }
  return table;
}

// Little-endian field encoders of the specification's types.
void PutU8(std::string& out, uint8_t v) { out += static_cast<char>(v); }
void PutU16(std::string& out, uint16_t v) {
  for (int i = 0; i < 2; ++i) out += static_cast<char>((v >> (8 * i)) & 0xFF);
}
void PutU32(std::string& out, uint32_t v) {
  for (int i = 0; i < 4; ++i) out += static_cast<char>((v >> (8 * i)) & 0xFF);
}
void PutU64(std::string& out, uint64_t v) {
  for (int i = 0; i < 8; ++i) out += static_cast<char>((v >> (8 * i)) & 0xFF);
}
// String and uint32-prefixed Bytes share one encoding.
void PutString(std::string& out, std::string_view s) {
  PutU32(out, static_cast<uint32_t>(s.size()));
  out += s;
}

// <opcode><u64 content length><content>.
std::string Record(uint8_t opcode, std::string_view content) {
  std::string record;
  record.reserve(9 + content.size());
  PutU8(record, opcode);
  PutU64(record, content.size());
  record += content;
  return record;
}

std::string JoinedSize(const std::vector<std::string>& records, uint64_t& bytes) {
  std::string joined;
  for (const std::string& r : records) joined += r;
  bytes = joined.size();
  return joined;
}

}  // namespace

uint32_t Crc32(std::string_view data, uint32_t crc) {
  static const std::array<uint32_t, 256> kTable = MakeCrcTable();
  uint32_t c = ~crc;
  for (const char byte : data) c = kTable[(c ^ static_cast<unsigned char>(byte)) & 0xFF] ^ (c >> 8);
  return ~c;
}

McapWriter::McapWriter(std::ostream& out, Options options)
    : out_(out), options_(std::move(options)) {
  if (options_.chunk_bytes == 0) throw std::invalid_argument("mcap: chunk_bytes must be > 0");
  std::string header;
  PutString(header, options_.profile);
  PutString(header, options_.library);
  Emit(kMagic);
  Emit(Record(kHeader, header));
}

void McapWriter::Emit(std::string_view bytes) {
  out_.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  position_ += bytes.size();
  data_crc_ = Crc32(bytes, data_crc_);
}

void McapWriter::CheckOpen() const {
  if (closed_) throw std::logic_error("mcap: the file is closed");
}

uint16_t McapWriter::AddSchema(const std::string& name, const std::string& encoding,
                               std::string_view data) {
  CheckOpen();
  if (schemas_.size() >= UINT16_MAX) throw std::length_error("mcap: too many schemas");
  const auto id = static_cast<uint16_t>(schemas_.size() + 1);
  std::string content;
  PutU16(content, id);
  PutString(content, name);
  PutString(content, encoding);
  PutString(content, data);
  schemas_.push_back(Record(kSchema, content));
  chunk_ += schemas_.back();
  return id;
}

uint16_t McapWriter::AddChannel(uint16_t schema_id, const std::string& topic,
                                const std::string& message_encoding,
                                const std::map<std::string, std::string>& metadata) {
  CheckOpen();
  if (schema_id > schemas_.size())
    throw std::invalid_argument("mcap: no schema " + std::to_string(schema_id));
  if (channels_.size() >= UINT16_MAX) throw std::length_error("mcap: too many channels");
  const auto id = static_cast<uint16_t>(channels_.size() + 1);
  std::string entries;
  for (const auto& [key, value] : metadata) {
    PutString(entries, key);
    PutString(entries, value);
  }
  std::string content;
  PutU16(content, id);
  PutU16(content, schema_id);
  PutString(content, topic);
  PutString(content, message_encoding);
  PutString(content, entries);  // Map: u32 byte length, then the entries
  channels_.push_back(Record(kChannel, content));
  sequences_.push_back(0);
  channel_counts_.push_back(0);
  chunk_ += channels_.back();
  return id;
}

void McapWriter::Write(uint16_t channel, uint64_t log_time_ns, uint64_t publish_time_ns,
                       std::string_view data) {
  CheckOpen();
  if (channel == 0 || channel > channels_.size())
    throw std::invalid_argument("mcap: no channel " + std::to_string(channel));
  std::string content;
  content.reserve(22 + data.size());
  PutU16(content, channel);
  PutU32(content, sequences_[channel - 1]++);
  PutU64(content, log_time_ns);
  PutU64(content, publish_time_ns);
  content += data;
  chunk_index_[channel].emplace_back(log_time_ns, chunk_.size());
  chunk_ += Record(kMessage, content);
  if (!chunk_has_messages_) {
    chunk_start_ns_ = chunk_end_ns_ = log_time_ns;
    chunk_has_messages_ = true;
  }
  chunk_start_ns_ = std::min(chunk_start_ns_, log_time_ns);
  chunk_end_ns_ = std::max(chunk_end_ns_, log_time_ns);
  if (message_count_ == 0) start_ns_ = end_ns_ = log_time_ns;
  start_ns_ = std::min(start_ns_, log_time_ns);
  end_ns_ = std::max(end_ns_, log_time_ns);
  ++message_count_;
  ++channel_counts_[channel - 1];
  if (chunk_.size() >= options_.chunk_bytes) FlushChunk();
}

void McapWriter::FlushChunk() {
  if (chunk_.empty()) return;
  const uint64_t chunk_start = position_;
  std::string content;
  content.reserve(44 + chunk_.size());
  PutU64(content, chunk_start_ns_);
  PutU64(content, chunk_end_ns_);
  PutU64(content, chunk_.size());  // uncompressed size
  PutU32(content, Crc32(chunk_));
  PutString(content, "");  // no compression
  PutU64(content, chunk_.size());
  content += chunk_;
  const std::string chunk = Record(kChunk, content);
  Emit(chunk);

  // One MessageIndex per channel of the chunk: (log time, offset in the chunk's records).
  std::string offsets;
  const uint64_t index_start = position_;
  for (const auto& [channel, entries] : chunk_index_) {
    std::string index;
    PutU16(index, channel);
    PutU32(index, static_cast<uint32_t>(entries.size() * 16));
    for (const auto& [time_ns, offset] : entries) {
      PutU64(index, time_ns);
      PutU64(index, offset);
    }
    PutU16(offsets, channel);
    PutU64(offsets, position_);
    Emit(Record(kMessageIndex, index));
  }

  std::string chunk_index;
  PutU64(chunk_index, chunk_start_ns_);
  PutU64(chunk_index, chunk_end_ns_);
  PutU64(chunk_index, chunk_start);
  PutU64(chunk_index, chunk.size());
  PutString(chunk_index, offsets);  // Map<u16, u64>: u32 byte length, then the entries
  PutU64(chunk_index, position_ - index_start);
  PutString(chunk_index, "");
  PutU64(chunk_index, chunk_.size());  // compressed size: stored as it is
  PutU64(chunk_index, chunk_.size());
  chunk_indexes_.push_back(Record(kChunkIndex, chunk_index));

  chunk_.clear();
  chunk_index_.clear();
  chunk_has_messages_ = false;
  chunk_start_ns_ = chunk_end_ns_ = 0;
}

void McapWriter::Close() {
  if (closed_) return;
  FlushChunk();
  std::string data_end;
  PutU32(data_end, data_crc_);
  Emit(Record(kDataEnd, data_end));

  const uint64_t summary_start = position_;
  std::string summary, summary_offsets;
  const auto group = [&](uint8_t opcode, const std::vector<std::string>& records) {
    uint64_t bytes = 0;
    const std::string joined = JoinedSize(records, bytes);
    if (bytes == 0) return;
    std::string offset;
    PutU8(offset, opcode);
    PutU64(offset, summary_start + summary.size());
    PutU64(offset, bytes);
    summary_offsets += Record(kSummaryOffset, offset);
    summary += joined;
  };
  std::string statistics;
  PutU64(statistics, message_count_);
  PutU16(statistics, static_cast<uint16_t>(schemas_.size()));
  PutU32(statistics, static_cast<uint32_t>(channels_.size()));
  PutU32(statistics, 0);  // attachments
  PutU32(statistics, 0);  // metadata
  PutU32(statistics, chunk_count());
  PutU64(statistics, start_ns_);
  PutU64(statistics, end_ns_);
  std::string counts;
  for (size_t i = 0; i < channel_counts_.size(); ++i) {
    PutU16(counts, static_cast<uint16_t>(i + 1));
    PutU64(counts, channel_counts_[i]);
  }
  PutString(statistics, counts);
  group(kSchema, schemas_);
  group(kChannel, channels_);
  group(kStatistics, {Record(kStatistics, statistics)});
  group(kChunkIndex, chunk_indexes_);

  const uint64_t summary_offset_start = summary_start + summary.size();
  std::string footer_prefix;
  PutU8(footer_prefix, kFooter);
  PutU64(footer_prefix, 8 + 8 + 4);
  PutU64(footer_prefix, summary_start);
  PutU64(footer_prefix, summary_offset_start);
  const uint32_t summary_crc = Crc32(footer_prefix, Crc32(summary_offsets, Crc32(summary)));
  std::string tail = summary + summary_offsets + footer_prefix;
  PutU32(tail, summary_crc);
  tail += kMagic;
  Emit(tail);
  out_.flush();
  closed_ = true;
}

}  // namespace teleop::server::app

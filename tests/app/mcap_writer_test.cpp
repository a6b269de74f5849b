#include "server/app/mcap_writer.h"

#include <gtest/gtest.h>

#include <sstream>
#include <stdexcept>
#include <string>

namespace teleop::server::app {
namespace {

// The little-endian unsigned integer of `n` bytes at `at` of `b`.
uint64_t Le(const std::string& b, size_t at, int n) {
  uint64_t v = 0;
  for (int i = n - 1; i >= 0; --i) v = (v << 8) | static_cast<unsigned char>(b.at(at + i));
  return v;
}
uint64_t U64(const std::string& b, size_t at) { return Le(b, at, 8); }
uint32_t U32(const std::string& b, size_t at) { return static_cast<uint32_t>(Le(b, at, 4)); }
uint16_t U16(const std::string& b, size_t at) { return static_cast<uint16_t>(Le(b, at, 2)); }
uint8_t U8(const std::string& b, size_t at) { return static_cast<uint8_t>(Le(b, at, 1)); }

const std::string kMagic("\x89MCAP0\r\n", 8);

TEST(Crc32, MatchesTheStandardCheckValue) {
  // The CRC-32/ISO-HDLC check value of "123456789" (the catalogue's, as zlib's crc32).
  EXPECT_EQ(Crc32("123456789"), 0xCBF43926u);
  EXPECT_EQ(Crc32(""), 0u);
  EXPECT_EQ(Crc32("The quick brown fox jumps over the lazy dog"), 0x414FA339u);
  EXPECT_EQ(Crc32("56789", Crc32("1234")), 0xCBF43926u);  // continued over two parts
}

TEST(McapWriter, EmptyFileHasMagicHeaderStatisticsAndFooter) {
  std::ostringstream out;
  McapWriter writer(out);
  writer.Close();
  const std::string b = out.str();
  // magic 8 + Header (1+8+4+0+4+10) 27 + DataEnd 13 + Statistics (1+8+46) 55
  // + one SummaryOffset (1+8+17) 26 + Footer (1+8+20) 29 + magic 8.
  ASSERT_EQ(b.size(), 166u);
  EXPECT_EQ(b.substr(0, 8), kMagic);
  EXPECT_EQ(b.substr(158), kMagic);
  EXPECT_EQ(U8(b, 8), 0x01);
  EXPECT_EQ(U64(b, 9), 18u);
  EXPECT_EQ(b.substr(25, 10), "bh4-teleop");
  EXPECT_EQ(U8(b, 35), 0x0F);  // DataEnd
  EXPECT_EQ(U32(b, 44), Crc32(b.substr(0, 35)));
  EXPECT_EQ(U8(b, 48), 0x0B);  // Statistics
  EXPECT_EQ(U64(b, 49), 46u);
  EXPECT_EQ(U64(b, 57), 0u);    // no messages
  EXPECT_EQ(U8(b, 103), 0x0E);  // SummaryOffset of the Statistics group
  EXPECT_EQ(U8(b, 112), 0x0B);
  EXPECT_EQ(U64(b, 113), 48u);
  EXPECT_EQ(U64(b, 121), 55u);
  EXPECT_EQ(U8(b, 129), 0x02);  // Footer
  EXPECT_EQ(U64(b, 130), 20u);
  EXPECT_EQ(U64(b, 138), 48u);   // summary start
  EXPECT_EQ(U64(b, 146), 103u);  // summary offset start
  EXPECT_EQ(U32(b, 154), Crc32(b.substr(48, 154 - 48)));
}

TEST(McapWriter, OneMessageLaysOutChunkIndexAndSummaryAsTheSpecSays) {
  std::ostringstream out;
  McapWriter writer(out);
  const uint16_t schema = writer.AddSchema("S", "jsonschema", "{}");
  const uint16_t channel = writer.AddChannel(schema, "/t", "json");
  EXPECT_EQ(schema, 1);
  EXPECT_EQ(channel, 1);
  writer.Write(channel, 1000, 999, R"({"a":1})");
  writer.Close();
  writer.Close();  // idempotent
  const std::string b = out.str();

  // Chunk at 35: records = Schema 36 (2+5+14+6 = 27 content) + Channel 31 (2+2+6+8+4 = 22)
  // + Message 38 (2+4+8+8+7 = 29) = 105 bytes; content 8+8+8+4+4+8+105 = 145.
  ASSERT_EQ(U8(b, 35), 0x06);
  ASSERT_EQ(U64(b, 36), 145u);
  EXPECT_EQ(U64(b, 44), 1000u);  // message start time
  EXPECT_EQ(U64(b, 52), 1000u);  // message end time
  EXPECT_EQ(U64(b, 60), 105u);   // uncompressed size
  const size_t records = 44 + 8 + 8 + 8 + 4 + 4 + 8;
  EXPECT_EQ(U32(b, 68), Crc32(b.substr(records, 105)));
  EXPECT_EQ(U32(b, 72), 0u);  // compression "" (empty)
  EXPECT_EQ(U64(b, 76), 105u);
  EXPECT_EQ(U8(b, records), 0x03);       // Schema
  EXPECT_EQ(U8(b, records + 36), 0x04);  // Channel
  const size_t message = records + 67;
  EXPECT_EQ(U8(b, message), 0x05);
  EXPECT_EQ(U64(b, message + 1), 29u);
  EXPECT_EQ(U16(b, message + 9), 1);       // channel
  EXPECT_EQ(U32(b, message + 11), 0u);     // sequence
  EXPECT_EQ(U64(b, message + 15), 1000u);  // log time
  EXPECT_EQ(U64(b, message + 23), 999u);   // publish time
  EXPECT_EQ(b.substr(message + 31, 7), R"({"a":1})");

  // MessageIndex at 35 + 154 = 189: channel 1, one (time, offset 67) entry.
  ASSERT_EQ(U8(b, 189), 0x07);
  EXPECT_EQ(U64(b, 190), 22u);
  EXPECT_EQ(U16(b, 198), 1);
  EXPECT_EQ(U32(b, 200), 16u);
  EXPECT_EQ(U64(b, 204), 1000u);
  EXPECT_EQ(U64(b, 212), 67u);
  // DataEnd at 220 with the CRC of everything before it.
  ASSERT_EQ(U8(b, 220), 0x0F);
  EXPECT_EQ(U32(b, 229), Crc32(b.substr(0, 220)));

  // Footer: summary at 233, its CRC over summary + offsets + the footer's first 25 bytes.
  const size_t footer = b.size() - 8 - 29;
  ASSERT_EQ(U8(b, footer), 0x02);
  EXPECT_EQ(U64(b, footer + 9), 233u);
  const uint64_t offsets = U64(b, footer + 17);
  EXPECT_EQ(U32(b, footer + 25), Crc32(b.substr(233, footer + 25 - 233)));
  // Four summary groups: Schema, Channel, Statistics, ChunkIndex (26 bytes each offset).
  ASSERT_EQ(footer - offsets, 4u * 26u);
  const uint8_t want[] = {0x03, 0x04, 0x0B, 0x08};
  for (size_t g = 0; g < 4; ++g) {
    const size_t at = offsets + 26 * g;
    EXPECT_EQ(U8(b, at), 0x0E);
    EXPECT_EQ(U8(b, at + 9), want[g]);
    EXPECT_EQ(U8(b, U64(b, at + 10)), want[g]) << "group " << g << " starts with its opcode";
  }
  // Statistics: 1 message, 1 schema, 1 channel, 1 chunk, times 1000..1000, {1: 1}.
  const size_t stats = U64(b, offsets + 26 * 2 + 10) + 9;
  EXPECT_EQ(U64(b, stats), 1u);
  EXPECT_EQ(U16(b, stats + 8), 1);
  EXPECT_EQ(U32(b, stats + 10), 1u);
  EXPECT_EQ(U32(b, stats + 22), 1u);
  EXPECT_EQ(U64(b, stats + 26), 1000u);
  EXPECT_EQ(U64(b, stats + 34), 1000u);
  EXPECT_EQ(U32(b, stats + 42), 10u);
  EXPECT_EQ(U16(b, stats + 46), 1);
  EXPECT_EQ(U64(b, stats + 48), 1u);
  // ChunkIndex: the chunk at 35, 154 bytes long, its MessageIndex at 189 (31 bytes).
  const size_t index = U64(b, offsets + 26 * 3 + 10) + 9;
  EXPECT_EQ(U64(b, index + 16), 35u);
  EXPECT_EQ(U64(b, index + 24), 154u);
  EXPECT_EQ(U32(b, index + 32), 10u);
  EXPECT_EQ(U16(b, index + 36), 1);
  EXPECT_EQ(U64(b, index + 38), 189u);
  EXPECT_EQ(U64(b, index + 46), 31u);
}

TEST(McapWriter, SmallChunksSplitMessagesAndCountThem) {
  std::ostringstream out;
  McapWriter::Options options;
  options.chunk_bytes = 1;  // every message closes its chunk
  McapWriter writer(out, options);
  const uint16_t a = writer.AddChannel(0, "/a", "json");
  const uint16_t c = writer.AddChannel(0, "/c", "json");
  writer.Write(a, 10, 10, "{}");
  writer.Write(c, 20, 20, "{}");
  writer.Write(a, 30, 30, "{}");
  EXPECT_EQ(writer.chunk_count(), 3u);
  EXPECT_EQ(writer.message_count(), 3u);
  writer.Close();
  EXPECT_EQ(static_cast<uint64_t>(out.str().size()), writer.bytes_written());
}

TEST(McapWriter, RefusesUnknownIdsAndWritesAfterClose) {
  std::ostringstream out;
  McapWriter writer(out);
  EXPECT_THROW(writer.AddChannel(3, "/t", "json"), std::invalid_argument);
  EXPECT_THROW(writer.Write(1, 0, 0, "{}"), std::invalid_argument);
  const uint16_t channel = writer.AddChannel(0, "/t", "json");
  EXPECT_THROW(writer.Write(channel + 1, 0, 0, "{}"), std::invalid_argument);
  writer.Close();
  EXPECT_THROW(writer.Write(channel, 0, 0, "{}"), std::logic_error);
  EXPECT_THROW(writer.AddSchema("S", "jsonschema", "{}"), std::logic_error);
  McapWriter::Options zero;
  zero.chunk_bytes = 0;
  std::ostringstream other;
  EXPECT_THROW(McapWriter(other, zero), std::invalid_argument);
}

}  // namespace
}  // namespace teleop::server::app

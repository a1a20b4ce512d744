// The MCAP writer and reader against each other and against the byte layout the spec
// defines (record opcodes at the offsets the indexes name).
#include <gtest/gtest.h>

#include <random>

#include "divcam/record/mcap_reader.hpp"
#include "divcam/record/mcap_writer.hpp"
#include "test_support.hpp"

namespace divcam::record {
namespace {

struct WrittenMessage {
  std::uint16_t channel;
  std::uint32_t sequence;
  std::uint64_t log_time;
  std::uint64_t publish_time;
  std::vector<std::uint8_t> data;
};

struct WrittenFile {
  std::vector<WrittenMessage> messages;
  std::vector<Metadata> metadata;
  std::vector<std::uint8_t> bytes;
};

std::uint64_t le64(const std::vector<std::uint8_t>& b, std::uint64_t at) {
  std::uint64_t v = 0;
  for (int i = 7; i >= 0; --i) v = (v << 8) | b.at(at + static_cast<std::uint64_t>(i));
  return v;
}

// Random channels, messages (sizes 0..2000, times in any order) and metadata records,
// with a random chunk size, so chunks hold from one to hundreds of messages.
WrittenFile write_random_file(std::mt19937& rng, const std::filesystem::path& path) {
  std::uniform_int_distribution<std::size_t> chunk_size(64, 20000);
  McapWriterOptions options;
  options.chunk_size = chunk_size(rng);
  WrittenFile file;
  {
    McapWriter writer(path.string(), options);
    const std::vector<std::uint8_t> schema_data{'{', '}'};
    const auto schema = writer.add_schema("test.Schema", "jsonschema", schema_data);
    const int channels = std::uniform_int_distribution<int>(1, 4)(rng);
    for (int c = 0; c < channels; ++c)
      writer.add_channel("/topic/" + std::to_string(c), "json", c % 2 == 0 ? schema : 0, {{"index", std::to_string(c)}});
    const int count = std::uniform_int_distribution<int>(0, 300)(rng);
    std::uniform_int_distribution<int> byte(0, 255);
    for (int i = 0; i < count; ++i) {
      WrittenMessage m;
      m.channel = static_cast<std::uint16_t>(std::uniform_int_distribution<int>(0, channels - 1)(rng));
      m.sequence = static_cast<std::uint32_t>(i);
      m.log_time = std::uniform_int_distribution<std::uint64_t>(1, 1'000'000'000'000ull)(rng);
      m.publish_time = m.log_time - 1;
      m.data.resize(std::uniform_int_distribution<std::size_t>(0, 2000)(rng));
      for (auto& b : m.data) b = static_cast<std::uint8_t>(byte(rng));
      writer.write_message(m.channel, m.sequence, m.log_time, m.publish_time, m.data);
      file.messages.push_back(std::move(m));
      if (std::uniform_int_distribution<int>(0, 60)(rng) == 0) {
        Metadata meta{"meta" + std::to_string(i), {{"i", std::to_string(i)}, {"x", "y"}}};
        writer.write_metadata(meta);
        file.metadata.push_back(std::move(meta));
      }
    }
    writer.close();
  }
  file.bytes = test::read_bytes(path);
  return file;
}

TEST(McapRoundTrip, ScanReturnsEveryMessageInWriteOrder) {
  const auto dir = test::scratch_dir();
  std::mt19937 rng(1234);
  for (int trial = 0; trial < 12; ++trial) {
    const auto path = dir / ("t" + std::to_string(trial) + ".mcap");
    const auto file = write_random_file(rng, path);
    McapReader reader(path.string());
    EXPECT_EQ(reader.header().profile, "x-divcam");
    MessageView m;
    std::size_t i = 0;
    while (reader.next(m)) {
      ASSERT_LT(i, file.messages.size());
      const auto& w = file.messages[i++];
      EXPECT_EQ(m.channel_id, w.channel);
      EXPECT_EQ(m.sequence, w.sequence);
      EXPECT_EQ(m.log_time, w.log_time);
      EXPECT_EQ(m.publish_time, w.publish_time);
      ASSERT_TRUE(std::equal(m.data.begin(), m.data.end(), w.data.begin(), w.data.end()));
    }
    EXPECT_EQ(i, file.messages.size());
    EXPECT_TRUE(reader.reached_data_end());
    EXPECT_TRUE(reader.problems().empty()) << reader.problems().front().message;
    ASSERT_EQ(reader.scanned_metadata().size(), file.metadata.size());
    for (std::size_t k = 0; k < file.metadata.size(); ++k) {
      EXPECT_EQ(reader.scanned_metadata()[k].name, file.metadata[k].name);
      EXPECT_EQ(reader.scanned_metadata()[k].entries, file.metadata[k].entries);
    }
    // A rewind replays the same data.
    reader.rewind();
    std::size_t again = 0;
    while (reader.next(m)) ++again;
    EXPECT_EQ(again, file.messages.size());
  }
}

TEST(McapRoundTrip, SummaryStatisticsCountWhatWasWritten) {
  const auto dir = test::scratch_dir();
  std::mt19937 rng(99);
  for (int trial = 0; trial < 12; ++trial) {
    const auto path = dir / ("t" + std::to_string(trial) + ".mcap");
    const auto file = write_random_file(rng, path);
    McapReader reader(path.string());
    ASSERT_TRUE(reader.summary().has_value());
    const auto& summary = *reader.summary();
    ASSERT_TRUE(summary.statistics.has_value());
    const auto& s = *summary.statistics;
    EXPECT_EQ(s.message_count, file.messages.size());
    EXPECT_EQ(s.metadata_count, file.metadata.size());
    EXPECT_EQ(s.chunk_count, summary.chunk_indexes.size());
    EXPECT_EQ(s.channel_count, summary.channels.size());
    EXPECT_EQ(s.schema_count, summary.schemas.size());
    std::map<std::uint16_t, std::uint64_t> counts;
    std::uint64_t lo = ~0ull, hi = 0;
    for (const auto& m : file.messages) {
      ++counts[m.channel];
      lo = std::min(lo, m.log_time);
      hi = std::max(hi, m.log_time);
    }
    for (const auto& [channel, count] : s.channel_message_counts) EXPECT_EQ(count, counts[channel]);
    if (!file.messages.empty()) {
      EXPECT_EQ(s.message_start_time, lo);
      EXPECT_EQ(s.message_end_time, hi);
    }
    ASSERT_EQ(summary.metadata_indexes.size(), file.metadata.size());
    for (std::size_t k = 0; k < file.metadata.size(); ++k) {
      const auto read = reader.read_metadata(summary.metadata_indexes[k]);
      ASSERT_TRUE(read.has_value());
      EXPECT_EQ(read->entries, file.metadata[k].entries);
    }
  }
}

// Chunk Index -> Chunk record -> Message Index -> Message record, decoded here by hand
// from the spec's field layout, independent of the reader.
TEST(McapRoundTrip, IndexesPointAtTheRecordsTheSpecPlacesThere) {
  const auto dir = test::scratch_dir();
  std::mt19937 rng(4321);
  for (int trial = 0; trial < 8; ++trial) {
    const auto path = dir / ("t" + std::to_string(trial) + ".mcap");
    const auto file = write_random_file(rng, path);
    const auto& b = file.bytes;
    ASSERT_TRUE(std::equal(kMcapMagic.begin(), kMcapMagic.end(), b.end() - 8));
    ASSERT_EQ(b[b.size() - 8 - 29], static_cast<std::uint8_t>(Opcode::footer));
    McapReader reader(path.string());
    std::size_t indexed_messages = 0;
    for (const auto& chunk : reader.summary()->chunk_indexes) {
      ASSERT_EQ(b.at(chunk.chunk_start_offset), static_cast<std::uint8_t>(Opcode::chunk));
      EXPECT_EQ(le64(b, chunk.chunk_start_offset + 1) + 9, chunk.chunk_length);
      // Chunk content: 3 x u64, u32 crc, string compression (u32 length 0), u64 records size.
      EXPECT_EQ(chunk.compression, "");
      const std::uint64_t records = chunk.chunk_start_offset + 9 + 8 + 8 + 8 + 4 + 4 + 8;
      EXPECT_EQ(le64(b, records - 8), chunk.uncompressed_size);
      for (const auto& [channel, index_offset] : chunk.message_index_offsets) {
        ASSERT_EQ(b.at(index_offset), static_cast<std::uint8_t>(Opcode::message_index));
        const std::uint64_t entries_bytes = b.at(index_offset + 11) | (b.at(index_offset + 12) << 8) |
                                            (b.at(index_offset + 13) << 16) |
                                            (static_cast<std::uint64_t>(b.at(index_offset + 14)) << 24);
        for (std::uint64_t e = 0; e < entries_bytes / 16; ++e) {
          const std::uint64_t time = le64(b, index_offset + 15 + 16 * e);
          const std::uint64_t offset = le64(b, index_offset + 15 + 16 * e + 8);
          const std::uint64_t message = records + offset;
          ASSERT_EQ(b.at(message), static_cast<std::uint8_t>(Opcode::message));
          EXPECT_EQ(b.at(message + 9) | (b.at(message + 10) << 8), channel);
          EXPECT_EQ(le64(b, message + 9 + 2 + 4), time);
          ++indexed_messages;
        }
      }
    }
    EXPECT_EQ(indexed_messages, file.messages.size());
  }
}

TEST(McapRoundTrip, AFileWithoutMessagesIsValidAndEmpty) {
  const auto path = test::scratch_dir() / "empty.mcap";
  McapWriter(path.string()).close();
  McapReader reader(path.string());
  MessageView m;
  EXPECT_FALSE(reader.next(m));
  EXPECT_TRUE(reader.reached_data_end());
  EXPECT_TRUE(reader.problems().empty());
  ASSERT_TRUE(reader.summary() && reader.summary()->statistics);
  EXPECT_EQ(reader.summary()->statistics->message_count, 0u);
}

TEST(McapRoundTrip, MisuseIsRefusedWithAClearError) {
  const auto path = test::scratch_dir() / "misuse.mcap";
  McapWriter writer(path.string());
  const std::vector<std::uint8_t> data{1, 2, 3};
  EXPECT_THROW(writer.write_message(3, 0, 0, 0, data), Error);
  EXPECT_THROW(writer.add_channel("/x", "json", 9), Error);
  writer.close();
  EXPECT_THROW(writer.write_metadata({"m", {}}), Error);
  EXPECT_THROW(McapWriter("/nonexistent-dir/x.mcap"), Error);
}

}  // namespace
}  // namespace divcam::record

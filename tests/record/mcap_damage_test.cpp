// Damaged recordings: truncation at every position, corrupt chunks, random bit flips,
// garbage. The reader must replay every intact frame, name the damage, and never crash.
#include <gtest/gtest.h>

#include <random>

#include "divcam/record/recording.hpp"
#include "test_support.hpp"

namespace divcam::record {
namespace {

struct Fixture {
  std::vector<image::Frame> frames;
  std::vector<std::uint8_t> bytes;
  Summary summary;
};

// 40 small GREY frames in chunks of about two frames each.
Fixture make_recording(const std::filesystem::path& path) {
  std::mt19937 rng(55);
  Fixture f;
  RecordingOptions options;
  options.mcap.chunk_size = 1500;
  RecordingWriter writer(path.string(), options);
  for (int i = 0; i < 40; ++i) {
    f.frames.push_back(test::random_frame(rng, image::PixelFormat::GREY, 32, 20, i % 3, 100 + i, 5'000'000 * i));
    writer.write_frame(f.frames.back().view(), f.frames.back().info);
  }
  writer.close();
  f.bytes = test::read_bytes(path);
  f.summary = *McapReader(path.string()).summary();
  return f;
}

// Magic plus the Header record the writer puts first.
std::uint64_t header_end() {
  const McapWriterOptions defaults;
  return 8 + 9 + 4 + defaults.profile.size() + 4 + defaults.library.size();
}

struct Replay {
  std::vector<image::Frame> frames;
  std::vector<ReadProblem> problems;
  std::size_t frames_before_last_problem = 0;
};

Replay replay(std::vector<std::uint8_t> bytes) {
  Replay r;
  RecordingReader reader(std::move(bytes), "damaged.mcap", [&](const ReadProblem& p) {
    r.problems.push_back(p);
    r.frames_before_last_problem = r.frames.size();
  });
  image::Frame frame;
  while (reader.next_frame(frame)) r.frames.push_back(frame);
  return r;
}

// Where each frame's Message record ends, from the chunk and message indexes.
struct MessageSpan {
  std::uint64_t chunk_records_start;  // chunk data is usable only past its header
  std::uint64_t end;
};

std::vector<MessageSpan> message_spans(const Fixture& f) {
  std::vector<MessageSpan> spans;
  for (const auto& chunk : f.summary.chunk_indexes) {
    const std::uint64_t records = chunk.chunk_start_offset + 9 + 40;
    std::uint64_t inner = 0;
    while (inner < chunk.uncompressed_size) {
      std::uint64_t length = 0;
      for (int i = 7; i >= 0; --i) length = (length << 8) | f.bytes[records + inner + 1 + static_cast<std::uint64_t>(i)];
      inner += 9 + length;
      spans.push_back({records, records + inner});
    }
  }
  return spans;
}

TEST(McapDamage, TruncationAnywhereReplaysEveryCompleteFrameThenReportsIt) {
  const auto f = make_recording(test::scratch_dir() / "r.mcap");
  const auto spans = message_spans(f);
  ASSERT_EQ(spans.size(), f.frames.size());
  const std::uint64_t data_end = f.summary.chunk_indexes.back().chunk_start_offset;
  for (std::uint64_t cut = 0; cut < f.bytes.size(); cut += 7) {
    std::vector<std::uint8_t> cut_bytes(f.bytes.begin(), f.bytes.begin() + static_cast<std::ptrdiff_t>(cut));
    if (cut < header_end()) {
      EXPECT_THROW(replay(cut_bytes), Error) << "cut at " << cut;
      continue;
    }
    const auto r = replay(cut_bytes);
    // Expected: every message whose record is complete and whose chunk header is.
    std::size_t expected = 0;
    for (const auto& s : spans)
      if (s.end <= cut && s.chunk_records_start <= cut) ++expected;
    ASSERT_EQ(r.frames.size(), expected) << "cut at " << cut;
    for (std::size_t i = 0; i < r.frames.size(); ++i) ASSERT_TRUE(test::same_frame(r.frames[i], f.frames[i]));
    if (expected < f.frames.size() || cut <= data_end) {
      ASSERT_FALSE(r.problems.empty()) << "cut at " << cut;
      EXPECT_EQ(r.problems.back().kind, ReadProblem::Kind::truncated) << r.problems.back().message;
      EXPECT_NE(r.problems.back().message.find("truncated"), std::string::npos);
      EXPECT_EQ(r.frames_before_last_problem, r.frames.size()) << "reported before the last intact frame";
    }
  }
}

TEST(McapDamage, ACorruptChunkIsSkippedAndNamedByItsOffset) {
  const auto f = make_recording(test::scratch_dir() / "r.mcap");
  const auto spans = message_spans(f);
  std::mt19937 rng(3);
  for (const auto& chunk : f.summary.chunk_indexes) {
    auto bytes = f.bytes;
    const std::uint64_t records = chunk.chunk_start_offset + 9 + 40;
    const auto at = records + std::uniform_int_distribution<std::uint64_t>(0, chunk.uncompressed_size - 1)(rng);
    bytes[at] ^= static_cast<std::uint8_t>(1 + std::uniform_int_distribution<int>(0, 254)(rng));
    const auto r = replay(bytes);

    std::vector<std::size_t> kept;
    for (std::size_t i = 0; i < spans.size(); ++i)
      if (spans[i].chunk_records_start != records) kept.push_back(i);
    ASSERT_EQ(r.frames.size(), kept.size());
    for (std::size_t i = 0; i < kept.size(); ++i) ASSERT_TRUE(test::same_frame(r.frames[i], f.frames[kept[i]]));
    ASSERT_FALSE(r.problems.empty());
    const auto& p = r.problems.front();
    EXPECT_EQ(p.kind, ReadProblem::Kind::corrupt);
    EXPECT_EQ(p.offset, chunk.chunk_start_offset);
    EXPECT_NE(p.message.find("Chunk at byte " + std::to_string(chunk.chunk_start_offset) + " failed its CRC check"),
              std::string::npos)
        << p.message;
    // The data section CRC covers the same bytes and says so at Data End.
    EXPECT_NE(r.problems.back().message.find("data section failed its CRC check"), std::string::npos);
  }
}

TEST(McapDamage, RandomByteFlipsNeverYieldADamagedFrameNorCrash) {
  const auto f = make_recording(test::scratch_dir() / "r.mcap");
  std::mt19937 rng(2024);
  std::uniform_int_distribution<std::size_t> position(0, f.bytes.size() - 1);
  for (int trial = 0; trial < 400; ++trial) {
    auto bytes = f.bytes;
    const int flips = std::uniform_int_distribution<int>(1, 6)(rng);
    for (int k = 0; k < flips; ++k) bytes[position(rng)] ^= static_cast<std::uint8_t>(1u << (rng() % 8));
    try {
      const auto r = replay(bytes);
      // Every frame delivered is one that was written (CRCs guard all frame bytes).
      for (const auto& frame : r.frames) {
        const auto index = frame.info.sequence - 100;
        ASSERT_LT(index, f.frames.size());
        ASSERT_TRUE(test::same_frame(frame, f.frames[index])) << "trial " << trial;
      }
    } catch (const Error&) {
      // Refusing a file whose magic or Header was hit is the right answer too.
    }
  }
}

TEST(McapDamage, GarbageIsRefusedWithAClearError) {
  std::mt19937 rng(8);
  for (int trial = 0; trial < 200; ++trial) {
    std::vector<std::uint8_t> bytes(std::uniform_int_distribution<std::size_t>(0, 4000)(rng));
    for (auto& b : bytes) b = static_cast<std::uint8_t>(rng());
    try {
      McapReader reader(bytes, "garbage.bin");
      FAIL() << "random bytes were accepted as MCAP";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("garbage.bin is not an MCAP file"), std::string::npos) << e.what();
    }
  }
  const std::vector<std::uint8_t> png{0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n', 0, 0, 0, 13};
  try {
    McapReader reader(png, "image.png");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("starts with 89 50 4E 47"), std::string::npos) << e.what();
  }
}

TEST(McapDamage, GarbageAfterAValidHeaderIsReportedNotFatal) {
  const auto f = make_recording(test::scratch_dir() / "r.mcap");
  std::mt19937 rng(17);
  for (int trial = 0; trial < 100; ++trial) {
    std::vector<std::uint8_t> bytes(f.bytes.begin(), f.bytes.begin() + static_cast<std::ptrdiff_t>(header_end()));
    bytes.resize(bytes.size() + std::uniform_int_distribution<std::size_t>(1, 3000)(rng));
    for (std::size_t i = header_end(); i < bytes.size(); ++i) bytes[i] = static_cast<std::uint8_t>(rng());
    const auto r = replay(bytes);
    EXPECT_FALSE(r.problems.empty());
  }
}

TEST(McapDamage, ADamagedSummaryIsIgnoredAndTheDataStillReplays) {
  const auto f = make_recording(test::scratch_dir() / "r.mcap");
  auto bytes = f.bytes;
  bytes[bytes.size() - 8 - 29 - 10] ^= 0x40;  // inside the summary offsets
  McapReader reader(bytes, "r.mcap");
  EXPECT_FALSE(reader.summary().has_value());
  ASSERT_FALSE(reader.problems().empty());
  EXPECT_NE(reader.problems().front().message.find("summary section failed its CRC check"), std::string::npos);
  EXPECT_EQ(replay(bytes).frames.size(), f.frames.size());
}

}  // namespace
}  // namespace divcam::record

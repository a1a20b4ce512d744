// Damaged recordings: truncation at every position, corrupt chunks, random bit flips,
// garbage. The reader must replay every intact frame, name the damage, and never crash.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "divcam/record/recording.hpp"
#include "divcam/record/recording_info.hpp"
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

// A corrupt length in the first record after the Header (the source's Metadata; the
// frames' Schema and Channel follow before the first chunk) made a scan skip or stop over
// every chunk: the reader resumes at the first chunk the summary indexes (whose schemas
// and channels stand in for the skipped ones), and `divcam info`, which reads the
// summary, reports the bytes a replay skips.
TEST(McapDamage, ACorruptLengthBeforeTheFirstChunkResumesAtTheSummarysChunks) {
  const auto dir = test::scratch_dir();
  std::mt19937 rng(56);
  std::vector<image::Frame> frames;
  {
    RecordingOptions options;
    options.mcap.chunk_size = 1500;
    RecordingWriter writer((dir / "r.mcap").string(), options);
    writer.write_metadata({std::string(kSourceMetadata), {{"source.uri", "synth:rails"}}});
    for (int i = 0; i < 10; ++i) {
      frames.push_back(test::random_frame(rng, image::PixelFormat::GREY, 32, 20, 0, i, 5'000'000 * i));
      writer.write_frame(frames.back().view(), frames.back().info);
    }
    writer.close();
  }
  const auto good = test::read_bytes(dir / "r.mcap");
  const auto summary = *McapReader(good, "r.mcap").summary();
  ASSERT_GE(summary.chunk_indexes.size(), 2u);
  const std::uint64_t first_chunk = summary.chunk_indexes.front().chunk_start_offset;
  const std::uint64_t at = header_end();
  ASSERT_LT(at, first_chunk) << "a record lies between the Header and the first chunk";
  ASSERT_EQ(good[at], 0x0C) << "the source's Metadata, which the writer puts before the chunks";
  EXPECT_TRUE(inspect_recording((dir / "r.mcap").string()).problems.empty());
  // Past the end of the file; into the first chunk; across every chunk to the summary.
  for (const std::uint64_t length : {std::uint64_t{1} << 40, first_chunk - at, good.size() - at - 200}) {
    auto bytes = good;
    for (int i = 0; i < 8; ++i) bytes[at + 1 + i] = static_cast<std::uint8_t>(length >> (8 * i));
    const auto r = replay(bytes);
    ASSERT_EQ(r.frames.size(), frames.size()) << "length " << length;
    for (std::size_t i = 0; i < frames.size(); ++i) EXPECT_TRUE(test::same_frame(r.frames[i], frames[i]));
    ASSERT_FALSE(r.problems.empty());
    const std::string skipped = "the " + std::to_string(first_chunk - at) + " bytes from " + std::to_string(at) +
                                " are skipped and reading resumes at that chunk";
    EXPECT_EQ(r.problems.front().offset, at);
    EXPECT_NE(r.problems.front().message.find(skipped), std::string::npos) << r.problems.front().message;
    for (const auto& p : r.problems) EXPECT_EQ(p.message.find("data section failed its CRC"), std::string::npos);

    test::write_bytes(dir / "bad.mcap", bytes);
    const auto info = inspect_recording((dir / "bad.mcap").string());
    EXPECT_TRUE(info.from_summary);
    EXPECT_EQ(info.frames, frames.size());
    // The skip (a length across the Metadata also makes its index point to a bad record).
    const auto named = std::find_if(info.problems.begin(), info.problems.end(), [&](const ReadProblem& p) {
      return p.offset == at && p.message.find(skipped) != std::string::npos;
    });
    EXPECT_NE(named, info.problems.end()) << "length " << length << ": " << info.problems.size() << " problems";
  }
}

}  // namespace
}  // namespace divcam::record

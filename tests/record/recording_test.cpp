// divcam recordings: frames of every format, JSON measurement messages and calibration
// metadata written by RecordingWriter, read back, and described by inspect_recording.
#include "divcam/record/recording.hpp"

#include <gtest/gtest.h>

#include <ctime>
#include <opencv2/core.hpp>
#include <random>
#include <set>

#include "divcam/image/convert.hpp"
#include "divcam/record/recording_info.hpp"
#include "test_support.hpp"

namespace divcam::record {
namespace {

using image::PixelFormat;

struct Written {
  std::vector<image::Frame> frames;
  std::vector<nlohmann::json> measurements;
  std::set<std::string> formats;
};

const nlohmann::json kMeasurementSchema = {
    {"title", "divcam.TrackDistance"},
    {"type", "object"},
    {"properties", {{"distance_m", {{"type", "number"}}}, {"sigma_m", {{"type", "number"}}}}}};

Written write_mixed(const std::filesystem::path& path, std::size_t chunk_size = 1 << 20) {
  std::mt19937 rng(77);
  Written w;
  RecordingOptions options;
  options.mcap.chunk_size = chunk_size;
  RecordingWriter writer(path.string(), options);
  const auto channel = writer.add_json_channel("/divcam/track_distance", kMeasurementSchema);
  writer.write_calibration({{"alpha", "-0.25"}, {"width", "64"}, {"height", "48"}});
  const PixelFormat formats[] = {PixelFormat::GREY, PixelFormat::YUYV, PixelFormat::NV12, PixelFormat::BGR24};
  for (int i = 0; i < 25; ++i) {
    const std::int64_t ts = 1'000'000'000 + 33'333'333LL * i;
    const std::uint64_t seq = i < 10 ? i : i + 2;  // a gap of two frames
    image::Frame frame;
    if (i % 5 == 4) {
      cv::Mat bgr(48, 64, CV_8UC3);
      cv::randu(bgr, 0, 255);
      image::from_mat(bgr, PixelFormat::MJPEG, frame);
      frame.info = {ts, seq};
    } else {
      frame = test::random_frame(rng, formats[i % 4], 64, 48, i % 2 == 0 ? 0 : 8, seq, ts);
    }
    writer.write_frame(frame.view(), frame.info);
    w.formats.insert(describe_format(frame.view()));
    w.frames.push_back(std::move(frame));
    if (i % 3 == 0) {
      nlohmann::json m{{"distance_m", 4.5 + 0.01 * i}, {"sigma_m", 0.002}};
      writer.write_json(channel, static_cast<std::uint64_t>(ts), m);
      w.measurements.push_back(m);
    }
  }
  EXPECT_EQ(writer.frames(), 25u);
  writer.close();
  return w;
}

TEST(Recording, FramesComeBackByteForByteInOrder) {
  const auto path = test::scratch_dir() / "mixed.mcap";
  const auto w = write_mixed(path);
  RecordingReader reader(path.string());
  image::Frame frame;
  std::size_t i = 0;
  while (reader.next_frame(frame)) {
    ASSERT_LT(i, w.frames.size());
    EXPECT_TRUE(test::same_frame(frame, w.frames[i])) << "frame " << i;
    ++i;
  }
  EXPECT_EQ(i, w.frames.size());
  EXPECT_TRUE(reader.problems().empty());
}

TEST(Recording, MeasurementsAreJsonWithAJsonSchema) {
  const auto path = test::scratch_dir() / "mixed.mcap";
  const auto w = write_mixed(path);
  McapReader reader(path.string());
  std::vector<nlohmann::json> read;
  MessageView m;
  while (reader.next(m)) {
    const auto& channel = reader.channels().at(m.channel_id);
    if (channel.message_encoding != "json") continue;
    EXPECT_EQ(channel.topic, "/divcam/track_distance");
    const auto& schema = reader.schemas().at(channel.schema_id);
    EXPECT_EQ(schema.encoding, "jsonschema");
    EXPECT_EQ(schema.name, "divcam.TrackDistance");
    EXPECT_EQ(nlohmann::json::parse(schema.data), kMeasurementSchema);
    read.push_back(nlohmann::json::parse(m.data));
  }
  EXPECT_EQ(read, w.measurements);
}

TEST(Recording, InfoFromTheSummaryNamesStreamsFramesFormatsAndCalibration) {
  const auto path = test::scratch_dir() / "mixed.mcap";
  const auto w = write_mixed(path);
  const auto info = inspect_recording(path.string());
  EXPECT_TRUE(info.from_summary);
  EXPECT_EQ(info.frames, 25u);
  EXPECT_EQ(info.messages, 25u + w.measurements.size());
  EXPECT_DOUBLE_EQ(info.duration_seconds(), 24 * 33'333'333LL * 1e-9);
  EXPECT_EQ(std::set<std::string>(info.formats.begin(), info.formats.end()), w.formats);
  // The measurements' channel came first; each frame channel with its first frame.
  ASSERT_EQ(info.streams.size(), 3u);
  EXPECT_EQ(info.streams[0].topic, "/divcam/track_distance");
  EXPECT_EQ(info.streams[0].messages, w.measurements.size());
  EXPECT_EQ(info.streams[1].topic, std::string(kDefaultFrameTopic));
  EXPECT_EQ(info.streams[1].schema_name, "foxglove.RawImage");
  EXPECT_EQ(info.streams[1].schema_encoding, "protobuf");
  EXPECT_EQ(info.streams[1].message_encoding, "protobuf");
  EXPECT_EQ(info.streams[1].messages, 20u);
  EXPECT_EQ(info.streams[2].topic, std::string(kDefaultFrameTopic) + "/compressed");
  EXPECT_EQ(info.streams[2].schema_name, "foxglove.CompressedImage");
  EXPECT_EQ(info.streams[2].messages, 5u);
  const auto calibration = std::find_if(info.metadata.begin(), info.metadata.end(),
                                        [](const Metadata& m) { return m.name == kCalibrationMetadata; });
  ASSERT_NE(calibration, info.metadata.end());
  EXPECT_EQ(calibration->entries.at("alpha"), "-0.25");
  const auto frames = std::find_if(info.metadata.begin(), info.metadata.end(),
                                   [](const Metadata& m) { return m.name == kFramesMetadata; });
  ASSERT_NE(frames, info.metadata.end());
  EXPECT_EQ(frames->entries.at("sequence_gaps"), "2");
  EXPECT_TRUE(info.problems.empty());
}

TEST(Recording, InfoOfATruncatedFileScansAndSaysSo) {
  const auto dir = test::scratch_dir();
  const auto w = write_mixed(dir / "full.mcap", 4096);
  auto bytes = test::read_bytes(dir / "full.mcap");
  bytes.resize(bytes.size() * 2 / 3);
  test::write_bytes(dir / "cut.mcap", bytes);
  const auto info = inspect_recording((dir / "cut.mcap").string());
  EXPECT_FALSE(info.from_summary);
  EXPECT_GT(info.frames, 5u);
  EXPECT_LT(info.frames, 25u);
  ASSERT_FALSE(info.problems.empty());
  EXPECT_EQ(info.problems.back().kind, ReadProblem::Kind::truncated);
  // The frames found are the first ones written, so their formats are among them.
  for (const auto& format : info.formats) EXPECT_TRUE(w.formats.contains(format)) << format;
}

// The MCAP log time is the one given (the realtime clock at capture), the message keeps
// the capture time, and a replay paces by the capture time.
TEST(Recording, TheLogTimeIsGivenAndTheMessageKeepsTheCaptureTime) {
  const auto path = test::scratch_dir() / "times.mcap";
  std::mt19937 rng(3);
  std::vector<image::Frame> frames;
  {
    RecordingWriter writer(path.string());
    for (int i = 0; i < 3; ++i) {
      frames.push_back(test::random_frame(rng, PixelFormat::GREY, 8, 4, 0, i, 7'000'000 + 40'000'000LL * i));
      writer.write_frame(frames.back().view(), frames.back().info, 1'700'000'000'000'000'000ULL + 1000 * i);
    }
    writer.close();
  }
  McapReader mcap(path.string());
  MessageView message;
  for (int i = 0; mcap.next(message); ++i) {
    EXPECT_EQ(message.log_time, 1'700'000'000'000'000'000ULL + 1000 * i);
    EXPECT_EQ(message.publish_time, message.log_time);
  }
  RecordingReader reader(path.string());
  image::Frame frame;
  for (const auto& written : frames) {
    ASSERT_TRUE(reader.next_frame(frame));
    EXPECT_TRUE(test::same_frame(frame, written));
  }
}

TEST(Recording, RealtimeAtIsTheRealtimeClockOfAMonotonicInstant) {
  const auto now = [](clockid_t clock) {
    timespec t{};
    clock_gettime(clock, &t);
    return static_cast<std::int64_t>(t.tv_sec) * 1'000'000'000 + t.tv_nsec;
  };
  const std::int64_t monotonic = now(CLOCK_MONOTONIC);
  const std::int64_t realtime = now(CLOCK_REALTIME);
  for (const std::int64_t ago : {std::int64_t{0}, std::int64_t{5'000'000'000}}) {
    const auto at = static_cast<std::int64_t>(realtime_at(monotonic - ago));
    EXPECT_NEAR(static_cast<double>(at - (realtime - ago)), 0.0, 20e6) << ago;  // within 20 ms
  }
}

TEST(Recording, BadInputIsRefusedWithTheReason) {
  const auto path = test::scratch_dir() / "bad.mcap";
  RecordingWriter writer(path.string());
  std::mt19937 rng(1);
  const auto frame = test::random_frame(rng, PixelFormat::GREY, 4, 4, 0, 0, -5);
  EXPECT_THROW(writer.write_frame(frame.view(), frame.info), Error);
  EXPECT_THROW(writer.write_json(77, 0, nlohmann::json::object()), Error);
  writer.close();
  EXPECT_THROW(inspect_recording((test::scratch_dir() / "missing.mcap").string()), Error);
}

}  // namespace
}  // namespace divcam::record

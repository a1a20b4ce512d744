// The shm: source against a real producer in this process: the frames it delivers are the
// published ones (pixels, capture time, sequence), a lagging reader's losses are counted
// as sequence gaps, a restart carries the sequence on, and a vanished producer ends the
// read with a message instead of a hang.
#include <gtest/gtest.h>

#include <optional>
#include <string>

#include "../shm/support.hpp"
#include "divcam/capture/frame_source.hpp"
#include "divcam/capture/shm_source.hpp"
#include "divcam/core/error.hpp"

namespace divcam::capture {
namespace {

using shm::Producer;
using shm::test::grey_config;
using shm::test::publish_pattern;
using shm::test::TestSegment;
using namespace std::chrono_literals;

// The next frame, failing the test on anything but a frame.
void expect_frame(FrameSource& source, image::Frame& out) {
  ASSERT_EQ(source.read(out, 1000ms), ReadStatus::frame);
}

// Whether `out` holds the pattern frame of shared-memory sequence `s` (tests/shm/pattern.h).
void expect_pattern(const image::Frame& out, std::uint64_t s) {
  const image::FrameView view = out.view();
  EXPECT_EQ(view.format, image::PixelFormat::GREY);
  EXPECT_EQ(view.width, 64);
  EXPECT_EQ(view.height, 8);
  EXPECT_EQ(out.info.timestamp_ns, pattern_capture_ns(s));
  EXPECT_EQ(pattern_errors(view.data.data(), view.data.size(), s), 0u) << "frame " << s;
}

TEST(ShmSourceTest, ParsesTheNameAndTheProducerUid) {
  EXPECT_EQ(parse_shm_uri("shm:cam0").name, "cam0");
  EXPECT_FALSE(parse_shm_uri("shm:cam0").producer_uid);
  EXPECT_EQ(parse_shm_uri("shm:cam0").wait, 10s);
  EXPECT_EQ(parse_shm_uri("shm:cam0?producer_uid=998").producer_uid, std::optional<uid_t>(998));
  EXPECT_EQ(parse_shm_uri("shm:cam0?wait_s=3").wait, 3s);
  const ShmUri both = parse_shm_uri("shm:cam0?wait_s=60&producer_uid=7");
  EXPECT_EQ(both.producer_uid, std::optional<uid_t>(7));
  EXPECT_EQ(both.wait, 60s);
  for (const std::string bad :
       {"shm:", "shm:?producer_uid=1", "shm:cam0?uid=1", "shm:cam0?producer_uid=", "shm:cam0?producer_uid=-1",
        "shm:cam0?producer_uid=12x", "shm:cam0?wait_s=0", "shm:cam0?wait_s=3601", "shm:cam0?wait_s=1.5",
        "shm:cam0?wait_s", "shm:cam0?wait_s=2&wait_s=3", "shm:cam0?producer_uid=1&", "shm:cam0?wait_s=2&uid=1"}) {
    try {
      (void)parse_shm_uri(bad);
      ADD_FAILURE() << bad << " was accepted";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("'" + bad + "'"), std::string::npos) << e.what();
    }
  }
}

TEST(ShmSourceTest, DeliversThePublishedFramesWithTheirTimesAndSequences) {
  TestSegment segment("source");
  Producer producer = Producer::create(segment.name(), grey_config(4, 64, 8));
  publish_pattern(producer);
  const auto source = open_source("shm:" + segment.name());
  const SourceInfo info = source->info();
  EXPECT_EQ(info.backend, "shm");
  EXPECT_EQ(info.width, 64);
  EXPECT_EQ(info.height, 8);
  EXPECT_EQ(info.metadata.at("frames.undistorted"), "true");
  EXPECT_EQ(std::stod(info.metadata.at("frames.alpha")), pattern_alpha(1));
  EXPECT_EQ(std::stod(info.metadata.at("frames.geometry.pixels_per_unit")), pattern_geometry(1).pixels_per_unit);
  image::Frame frame;
  for (std::uint64_t s = 1; s <= 3; ++s) {
    if (s > 1) publish_pattern(producer);
    expect_frame(*source, frame);
    EXPECT_EQ(frame.info.sequence, s);
    expect_pattern(frame, s);
  }
  EXPECT_EQ(source->read(frame, 10ms), ReadStatus::timeout);
  EXPECT_EQ(source->stats().frames, 3u);
  EXPECT_EQ(source->stats().sequence_gaps, 0u);
}

TEST(ShmSourceTest, CountsTheFramesALaggingReaderMissedAsGaps) {
  TestSegment segment("lagging");
  Producer producer = Producer::create(segment.name(), grey_config(4, 64, 8));
  publish_pattern(producer);
  const auto source = open_source("shm:" + segment.name());
  image::Frame frame;
  expect_frame(*source, frame);
  for (int i = 0; i < 10; ++i) publish_pattern(producer);  // 2 to 11; the ring keeps 8 to 11
  expect_frame(*source, frame);
  EXPECT_EQ(frame.info.sequence, 8u);
  expect_pattern(frame, 8);
  EXPECT_EQ(source->stats().sequence_gaps, 6u);  // 2 to 7
}

TEST(ShmSourceTest, ContinuesTheSequenceAcrossAProducerRestart) {
  TestSegment segment("restart");
  std::optional<Producer> producer = Producer::create(segment.name(), grey_config(4, 64, 8));
  publish_pattern(*producer);
  publish_pattern(*producer);
  const auto source = open_source("shm:" + segment.name());  // delivers 2, the newest
  image::Frame frame;
  expect_frame(*source, frame);
  EXPECT_EQ(frame.info.sequence, 2u);
  producer.reset();
  producer = Producer::create(segment.name(), grey_config(4, 64, 8));
  publish_pattern(*producer);
  expect_frame(*source, frame);
  EXPECT_EQ(frame.info.sequence, 3u);  // the new producer's 1, after the old one's 2
  expect_pattern(frame, 1);
  EXPECT_EQ(source->stats().reconnects, 1u);
  EXPECT_EQ(source->stats().sequence_gaps, 0u);
}

TEST(ShmSourceTest, AVanishedProducerEndsTheReadWithItsReason) {
  TestSegment segment("gone");
  std::optional<Producer> producer = Producer::create(segment.name(), grey_config(4, 64, 8));
  publish_pattern(*producer);
  const auto source = open_source("shm:" + segment.name() + "?wait_s=1");
  image::Frame frame;
  expect_frame(*source, frame);
  producer.reset();  // CLOSED, as divcamd leaves its segment when it stops
  std::string message;
  for (int i = 0; i < 10 && message.empty(); ++i) {  // wait_s of 500 ms reads, with margin
    try {
      EXPECT_EQ(source->read(frame, 500ms), ReadStatus::timeout);
    } catch (const Error& e) {
      message = e.what();
    }
  }
  EXPECT_NE(message.find("shm:" + segment.name() + "?wait_s=1: no frame for 1 s; is divcamd running? (its producer, pid " +
                         std::to_string(getpid()) + ", has exited)"),
            std::string::npos)
      << message;
}

TEST(ShmSourceTest, RefusesASegmentWithoutProducerOrFrames) {
  TestSegment segment("stale");
  const std::string uri = "shm:" + segment.name() + "?wait_s=1";
  try {
    (void)open_source(uri);
    ADD_FAILURE() << "a missing segment was opened";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("does not exist"), std::string::npos) << e.what();
  }
  std::optional<Producer> producer = Producer::create(segment.name(), grey_config(4, 64, 8));
  try {
    (void)open_source(uri);  // alive, but it publishes nothing
    ADD_FAILURE() << "a segment without frames was opened";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(uri + ": no frame for 1 s; is divcamd running? (its producer, pid " +
                                         std::to_string(getpid()) + ", is running but publishes nothing)"),
              std::string::npos)
        << e.what();
  }
  publish_pattern(*producer);
  producer.reset();  // its last frame stays in the segment, which no producer holds
  try {
    (void)open_source(uri);
    ADD_FAILURE() << "the segment of a stopped producer was opened";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("has exited"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace divcam::capture

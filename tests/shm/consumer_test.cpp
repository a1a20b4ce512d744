// The consumer's reading protocol (docs/shm-protocol.md) within one process: every field
// round-trips, sequence gaps are counted exactly, an open slot is never returned,
// waiting wakes on a commit, and a replaced segment is re-attached.
#include <fcntl.h>
#include <sys/mman.h>

#include <algorithm>
#include <random>
#include <thread>
#include <utility>

#include "divcam/core/error.hpp"
#include "divcam/image/pixel_format.hpp"
#include "support.hpp"

namespace divcam::shm::test {
namespace {

TEST(ShmConsumer, EveryFieldRoundTripsForRandomConfigs) {
  std::mt19937 rng(81);
  for (int config = 0; config < 20; ++config) {
    TestSegment segment("roundtrip");
    const auto slots = std::uniform_int_distribution<std::uint32_t>(2, 9)(rng);
    ProducerConfig c = grey_config(slots, 8 * std::uniform_int_distribution<int>(1, 60)(rng),
                                   std::uniform_int_distribution<int>(1, 50)(rng));
    if (config % 2) c.format = image::PixelFormat::BGR24;
    Producer p = Producer::create(segment.name(), c);
    Consumer consumer = Consumer::attach(segment.name());
    EXPECT_EQ(consumer.epoch(), p.epoch());
    ReceivedFrame f;
    for (std::uint64_t s = 1; s <= 3 * slots + 2; ++s) {
      const std::int64_t before = clock_ns(CLOCK_MONOTONIC);
      ASSERT_EQ(publish_pattern(p), s);
      const std::int64_t after = clock_ns(CLOCK_MONOTONIC);
      ASSERT_TRUE(consumer.next(f, 0ns));
      EXPECT_EQ(f.frame.sequence, s);
      EXPECT_EQ(f.missed, 0u);
      EXPECT_FALSE(f.reattached);
      EXPECT_EQ(f.epoch, p.epoch());
      EXPECT_TRUE(is_pattern_frame(f.frame, f.pixels));
      EXPECT_GE(f.frame.publish_ns, before);
      EXPECT_LE(f.frame.publish_ns, after);
      EXPECT_EQ(f.frame.fourcc, image::fourcc(c.format));
      EXPECT_EQ(f.frame.width, static_cast<std::uint32_t>(c.width));
      EXPECT_EQ(f.frame.height, static_cast<std::uint32_t>(c.height));
      EXPECT_EQ(f.frame.stride, image::min_stride(c.format, c.width));
      const image::FrameView view = f.view();
      EXPECT_EQ(view.format, c.format);
      EXPECT_EQ(view.data.size(), p.header().pixel_capacity);
    }
    EXPECT_FALSE(consumer.next(f, 0ns));  // nothing newer
    EXPECT_EQ(consumer.stats().frames, 3 * slots + 2);
  }
}

// The ring keeps the newest N frames: after a burst the consumer gets
// max(last + 1, head - N + 1) and is told how many it missed in between.
TEST(ShmConsumer, MissedCountsOverwrittenFramesExactly) {
  std::mt19937 rng(82);
  for (int config = 0; config < 10; ++config) {
    TestSegment segment("missed");
    const auto slots = std::uniform_int_distribution<std::uint32_t>(2, 8)(rng);
    Producer p = Producer::create(segment.name(), grey_config(slots, 16, 4));
    Consumer consumer = Consumer::attach(segment.name());
    std::uint64_t head = 0, last = 0, missed_total = 0;
    ReceivedFrame f;
    for (int round = 0; round < 60; ++round) {
      const int burst = std::uniform_int_distribution<int>(0, 3 * static_cast<int>(slots))(rng);
      for (int i = 0; i < burst; ++i) head = publish_pattern(p);
      const bool latest = round % 3 == 2;
      const bool got = latest ? consumer.latest(f, 0ns) : consumer.next(f, 0ns);
      ASSERT_EQ(got, head > last) << "round " << round;
      if (!got) continue;
      const std::uint64_t oldest_in_ring = head >= slots ? head - slots + 1 : 1;
      const std::uint64_t expected = latest ? head : std::max(last + 1, oldest_in_ring);
      EXPECT_EQ(f.frame.sequence, expected);
      EXPECT_EQ(f.missed, expected - last - 1);
      EXPECT_TRUE(is_pattern_frame(f.frame, f.pixels));
      missed_total += f.missed;
      last = expected;
    }
    EXPECT_EQ(consumer.stats().missed, missed_total);
  }
}

TEST(ShmConsumer, TheFirstReadReturnsTheNewestFrameBeforeAttaching) {
  TestSegment segment("first");
  Producer p = Producer::create(segment.name(), grey_config(4, 16, 4));
  for (int i = 0; i < 7; ++i) publish_pattern(p);
  Consumer consumer = Consumer::attach(segment.name());
  ReceivedFrame f;
  ASSERT_TRUE(consumer.next(f, 0ns));
  EXPECT_EQ(f.frame.sequence, 7u);
  EXPECT_EQ(f.missed, 0u);  // history before attaching is not missed
}

// A slot between begin_frame and commit_frame is odd (seqlock): its old frame is gone
// and the new one not there yet, so the reader skips it and counts it missed.
TEST(ShmConsumer, ASlotBeingWrittenIsNeverReturned) {
  TestSegment segment("open");
  Producer p = Producer::create(segment.name(), grey_config(2, 16, 4));
  Consumer consumer = Consumer::attach(segment.name());
  publish_pattern(p);
  publish_pattern(p);
  const SlotWriter open = p.begin_frame();  // frame 3 reuses frame 1's slot
  fill_pattern(open.pixels, open.capacity / 2, 3);  // half written
  ReceivedFrame f;
  ASSERT_TRUE(consumer.next(f, 0ns));
  EXPECT_EQ(f.frame.sequence, 2u);
  EXPECT_EQ(f.missed, 1u);
  EXPECT_FALSE(consumer.next(f, 0ns));  // frame 3 is not committed
  fill_pattern(open.pixels, open.capacity, 3);
  p.commit_frame({pattern_capture_ns(3), 1003, pattern_alpha(3), 0, pattern_geometry(3)}, pattern_measurement(3));
  ASSERT_TRUE(consumer.next(f, 0ns));
  EXPECT_EQ(f.frame.sequence, 3u);
  EXPECT_TRUE(is_pattern_frame(f.frame, f.pixels));
}

TEST(ShmConsumer, AWaitingReaderIsWokenByACommit) {
  TestSegment segment("wake");
  Producer p = Producer::create(segment.name(), grey_config(4, 16, 4));
  Consumer consumer = Consumer::attach(segment.name());
  ReceivedFrame f;
  EXPECT_FALSE(consumer.next(f, 1ms));  // times out without a frame
  std::thread producer([&] {
    std::this_thread::sleep_for(50ms);
    publish_pattern(p);
  });
  const bool got = consumer.next(f, -1ns);  // no limit: only the wake-up ends it
  producer.join();
  ASSERT_TRUE(got);
  EXPECT_EQ(f.frame.sequence, 1u);
}

TEST(ShmConsumer, ReadIntoCallerMemoryCopiesAtMostItsSize) {
  TestSegment segment("span");
  Producer p = Producer::create(segment.name(), grey_config(4, 64, 4));
  Consumer consumer = Consumer::attach(segment.name());
  publish_pattern(p);
  publish_pattern(p);
  FrameRecord r;
  ASSERT_TRUE(consumer.read(ReadMode::Next, 0ns, r, {}));  // measurement only
  EXPECT_EQ(r.frame.sequence, 1u);
  EXPECT_EQ(r.frame.pixel_bytes, 256u);
  EXPECT_EQ(r.frame.measurement.distance_m, pattern_measurement(1).distance_m);
  std::vector<std::uint8_t> half(128, 0);
  ASSERT_TRUE(consumer.read(ReadMode::Next, 0ns, r, half));
  EXPECT_EQ(pattern_errors(half.data(), half.size(), 2), 0u);
}

TEST(ShmConsumer, AttachNamesWhatIsWrong) {
  TestSegment segment("attach");
  try {
    Consumer::attach(segment.name(), 20ms);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("/" + segment.name() + " does not exist"),
              std::string::npos)
        << e.what();
  }
  // Headers of an older and a newer ABI version: both versions named, and which side to update.
  const std::pair<std::uint32_t, std::string> versions[] = {
      {DIVCAM_SHM_ABI_VERSION - 1, "writes ABI version 1, this reader reads version 2 (update the producer"},
      {DIVCAM_SHM_ABI_VERSION + 1, "writes ABI version 3, this reader reads version 2 (update the consumer"}};
  for (const auto& [version, message] : versions) {
    const int fd = shm_open(("/" + segment.name()).c_str(), O_RDWR | O_CREAT | O_TRUNC, 0600);
    ASSERT_GE(fd, 0);
    divcam_shm_header h{};
    h.magic = DIVCAM_SHM_MAGIC;
    h.abi_version = version;
    ASSERT_EQ(write(fd, &h, sizeof h), static_cast<ssize_t>(sizeof h));
    close(fd);
    try {
      Consumer::attach(segment.name());
      FAIL();
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(message), std::string::npos) << e.what();
    }
  }
}

TEST(ShmConsumer, AttachWaitsForTheSegmentToAppear) {
  TestSegment segment("appear");
  std::optional<Producer> p;
  std::thread creator([&] {
    std::this_thread::sleep_for(30ms);
    p.emplace(Producer::create(segment.name(), grey_config(2, 16, 4)));
  });
  Consumer consumer = Consumer::attach(segment.name(), 10s);
  creator.join();
  EXPECT_EQ(consumer.epoch(), p->epoch());
}

// A producer restart: the consumer drains the old segment, then re-attaches to the new
// one (new epoch, new format), counting the new epoch from its first frame.
TEST(ShmConsumer, ReattachesAfterTheProducerIsReplaced) {
  TestSegment segment("restart");
  std::optional<Producer> p(Producer::create(segment.name(), grey_config(4, 16, 4)));
  const std::uint64_t old_epoch = p->epoch();
  Consumer consumer = Consumer::attach(segment.name());
  for (int i = 0; i < 3; ++i) publish_pattern(*p);
  ReceivedFrame f;
  ASSERT_TRUE(consumer.next(f, 0ns));
  EXPECT_EQ(f.frame.sequence, 1u);
  EXPECT_TRUE(consumer.producer_alive());
  p.reset();  // clean exit: CLOSED
  EXPECT_FALSE(consumer.producer_alive());
  p.emplace(Producer::create(segment.name(), grey_config(4, 40, 2)));
  EXPECT_NE(p->epoch(), old_epoch);
  publish_pattern(*p);
  publish_pattern(*p);
  std::vector<std::pair<std::uint64_t, bool>> seen;
  while (consumer.next(f, 0ns)) {
    EXPECT_TRUE(is_pattern_frame(f.frame, f.pixels));
    EXPECT_EQ(f.missed, 0u);
    EXPECT_EQ(f.frame.width, f.epoch == old_epoch ? 16u : 40u);
    seen.emplace_back(f.frame.sequence, f.reattached);
  }
  const std::vector<std::pair<std::uint64_t, bool>> expected = {
      {2, false}, {3, false}, {1, true}, {2, false}};
  EXPECT_EQ(seen, expected);
  EXPECT_EQ(consumer.epoch(), p->epoch());
  EXPECT_EQ(consumer.stats().reattaches, 1u);
  EXPECT_TRUE(consumer.producer_alive());
}

// Unlinked and recreated without the old segment being woken: found at the timeout.
TEST(ShmConsumer, ReattachesToASegmentRecreatedAfterAnExplicitRemove) {
  TestSegment segment("removed");
  std::optional<Producer> p(Producer::create(segment.name(), grey_config(4, 16, 4)));
  Consumer consumer = Consumer::attach(segment.name());
  Producer::remove(segment.name());
  Producer second = Producer::create(segment.name(), grey_config(4, 16, 4));
  publish_pattern(second);
  ReceivedFrame f;
  ASSERT_TRUE(consumer.next(f, 1s));  // the wait times out, re-attaches, and reads
  EXPECT_TRUE(f.reattached);
  EXPECT_EQ(f.epoch, second.epoch());
  EXPECT_EQ(f.frame.sequence, 1u);
}

TEST(ShmConsumer, HeartbeatAgeFollowsTheProducer) {
  TestSegment segment("heartbeat");
  Producer p = Producer::create(segment.name(), grey_config(2, 16, 4));
  Consumer consumer = Consumer::attach(segment.name());
  const std::int64_t before = clock_ns(CLOCK_MONOTONIC);
  p.heartbeat();
  const std::int64_t age = consumer.heartbeat_age_ns();
  EXPECT_GE(age, 0);
  EXPECT_LE(age, clock_ns(CLOCK_MONOTONIC) - before);
  EXPECT_GE(consumer.header().heartbeat_ns, before);
}

}  // namespace
}  // namespace divcam::shm::test

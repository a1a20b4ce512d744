// The freshest-frame hand-off: newest wins, replaced frames are reported, no allocation
// once warm, close wakes the consumer.
#include <gtest/gtest.h>

#include <set>
#include <thread>

#include "divcam/daemon/frame_mailbox.hpp"

namespace divcam::daemon {
namespace {

using namespace std::chrono_literals;

void fill(image::Frame& frame, std::uint64_t sequence) {
  frame.reset(image::PixelFormat::GREY, 64, 48);
  frame.info.sequence = sequence;
}

TEST(FrameMailbox, DeliversTheFreshestFrameAndCountsReplacedOnes) {
  FrameMailbox box;
  fill(box.back(), 1);
  EXPECT_FALSE(box.post());
  fill(box.back(), 2);
  EXPECT_TRUE(box.post());  // frame 1 was never taken: dropped
  ASSERT_TRUE(box.take(0ms));
  EXPECT_EQ(box.front().info.sequence, 2u);
  EXPECT_FALSE(box.take(1ms));  // nothing new
}

TEST(FrameMailbox, ReusesItsThreeFramesWithoutAllocating) {
  FrameMailbox box;
  std::set<const std::uint8_t*> buffers;
  for (std::uint64_t i = 0; i < 30; ++i) {
    fill(box.back(), i);
    box.post();
    ASSERT_TRUE(box.take(0ms));
    buffers.insert(box.front().bytes().data());
  }
  EXPECT_LE(buffers.size(), 3u);
}

TEST(FrameMailbox, CloseWakesAWaitingConsumer) {
  FrameMailbox box;
  std::thread closer([&] {
    std::this_thread::sleep_for(20ms);
    box.close();
  });
  const auto start = std::chrono::steady_clock::now();
  EXPECT_FALSE(box.take(10s));
  EXPECT_LT(std::chrono::steady_clock::now() - start, 5s);
  EXPECT_TRUE(box.closed());
  closer.join();
}

TEST(FrameMailbox, AFramePostedBeforeCloseIsStillDelivered) {
  FrameMailbox box;
  fill(box.back(), 7);
  box.post();
  box.close();
  EXPECT_FALSE(box.closed());
  ASSERT_TRUE(box.take(0ms));
  EXPECT_EQ(box.front().info.sequence, 7u);
  EXPECT_TRUE(box.closed());
}

TEST(FrameMailbox, LosslessPostWaitsForTheConsumerAndDropsNothing) {
  FrameMailbox box;
  constexpr std::uint64_t kFrames = 200;
  std::thread producer([&] {
    for (std::uint64_t i = 1; i <= kFrames; ++i) {
      fill(box.back(), i);
      box.post_when_free();
    }
    box.close();
  });
  std::uint64_t expected = 1;
  while (box.take(5s)) {
    EXPECT_EQ(box.front().info.sequence, expected);
    ++expected;
    if (expected % 50 == 0) std::this_thread::sleep_for(2ms);  // a slow stage now and then
  }
  producer.join();
  EXPECT_EQ(expected, kFrames + 1);
}

TEST(FrameMailbox, CloseReleasesABlockedLosslessProducer) {
  FrameMailbox box;
  fill(box.back(), 1);
  box.post();
  std::thread producer([&] {
    fill(box.back(), 2);
    box.post_when_free();  // blocks: frame 1 is never taken
  });
  std::this_thread::sleep_for(20ms);
  box.close();
  producer.join();  // returns instead of hanging
  SUCCEED();
}

}  // namespace
}  // namespace divcam::daemon
